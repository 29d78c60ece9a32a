#!/usr/bin/env bash
# Next call (prepared at main 5c48183). Results go to /tmp/res and come back packed as
# $OUT/res.txz (the device returns at most 8 files). L: the call's limit in seconds.
#   ./strata, tests/: main 5c48183 (spread: 8 lanes for lists <= 2^15 rays)
#   ab/strata.d3ba119 (no spread), ab/strata.04de6bb (rgba read-back, three waits),
#   ab/strata.ae6230b (spread from half the tile, up to 8 lanes, no cone),
#   ab/strata.f74bb67 + ab/fused.f74bb67 (branch spread-cone, rebased on 5c48183: spread within the cone)
set -u
L=${L:-450}
OUT_REAL=$OUT; R=/tmp/res; rm -rf $R; mkdir -p $R/check $R/ab
export L R
timeout -k 5 $((L - 15)) bash "$(dirname "$0")/steps25.sh"
echo "steps rc=$? $SECONDS s" >> $R/card.txt
tar cJf $OUT_REAL/res.txz -C $R . ; cp $R/card.txt $OUT_REAL/ 2>/dev/null; cat $R/card.txt
