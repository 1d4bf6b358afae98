# A collection as a Kubernetes Indexed Job: one pod per shard (completions = shards), each
# running deploy/collect-shard.sh, which reads JOB_COMPLETION_INDEX. The shards go to a shared
# volume; merge-job.yaml joins them once this Job is complete:
#   kubectl apply -f collect-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/tactus-collect
#   kubectl apply -f merge-job.yaml
# The image must hold the tactus binary, the repository's assets/ and deploy/ (at /tactus)
# and MuJoCo's library where the binary's rpath points; the PersistentVolumeClaim
# tactus-data must allow ReadWriteMany.
apiVersion: batch/v1
kind: Job
metadata:
  name: tactus-collect
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: tactus:latest
          command: ["/tactus/deploy/collect-shard.sh"]
          args: ["--objects", "mug,box", "--per-object", "5000", "--seed", "1"]
          env:
            - name: TACTUS_SHARD_COUNT
              value: "8" # = completions
            - name: TACTUS_OUT
              value: /data/shards
            - name: TACTUS_THREADS
              value: "4"
          resources:
            requests:
              cpu: "4"
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: tactus-data
