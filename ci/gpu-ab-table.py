#!/usr/bin/env python3
"""The medians of ci/gpu-ab.sh's JSON, one line per scene and configuration: device/wall
ms of BASE for each round, then of NEW for each round.  python3 gpu-ab-table.py LOGDIR BASE NEW"""
import json, sys, glob, os, collections
d, names = sys.argv[1], sys.argv[2:4]
res = collections.defaultdict(dict)
for f in sorted(glob.glob(os.path.join(d, '*.json'))):
    name = os.path.basename(f)[:-5]  # strata.base-paper51-1
    parts = name.split('-')
    binary, scene, rnd = parts[0], '-'.join(parts[1:-1]), parts[-1]
    if binary not in names:
        continue
    for r in json.load(open(f)):
        if r['config_detail']['algo'] != 'layered':
            continue
        dev = r['device_ms']['median'] if r['device_ms'] else None
        key = (scene + ('/' + str(r['sweep']['value']) if r.get('sweep') else ''), r['config'])
        res[key][(binary, rnd)] = (dev, r['wall_ms']['median'], r.get('error') and r['error'].get('within_1_255'))
for (scene, cfg), v in sorted(res.items()):
    cells = []
    for b in names:
        for rnd in sorted({k[1] for k in v}):
            x = v.get((b, rnd))
            cells.append('%s/%s' % (('%.3f' % x[0]) if x and x[0] else '-', ('%.3f' % x[1]) if x else '-'))
    print('%-10s %-48s %s' % (scene, cfg, '  '.join(cells)))
