# Joins the shards of collect-job.yaml into /data/grasps.parquet (run it once that Job is
# complete; see collect-job.yaml).
apiVersion: batch/v1
kind: Job
metadata:
  name: tactus-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: tactus:latest
          command: ["/tactus/deploy/merge.sh", "/data/grasps.parquet"]
          env:
            - name: TACTUS_OUT
              value: /data/shards
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: tactus-data
