# Tiles of one image as a Kubernetes Indexed Job: pod I renders tiles I*8 .. I*8+7 of 64
# in one process, on a volume the pods share; a second Job assembles them once the first
# has completed (kubectl wait --for=condition=complete job/strata-tiles).
apiVersion: batch/v1
kind: Job
metadata:
  name: strata-tiles
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: strata
          image: strata:latest
          workingDir: /data
          env:
            - name: BACKEND
              value: cuda
          command: ["sh", "-c"]
          args:
            - >-
              mkdir -p tiles && first=$((JOB_COMPLETION_INDEX * 8)) &&
              exec strata render scene.toml --backend "$BACKEND"
              --tile "$first..$((first + 7))/64" -o tiles/t%04d.pfm
          resources:
            limits:
              nvidia.com/gpu: "1"
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: strata-data
---
apiVersion: batch/v1
kind: Job
metadata:
  name: strata-assemble
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: strata
          image: strata:latest
          workingDir: /data
          command: ["sh", "-c"]
          args:
            - exec strata assemble tiles/t*.pfm -o out.png --float-out out.pfm
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: strata-data
