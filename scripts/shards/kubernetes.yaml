# A proof split into 8 shards as a Kubernetes Indexed Job (one pod per part), writing the
# partial certificates to a shared volume; then a Job that merges and audits them.
#   kubectl apply -f scripts/shards/kubernetes.yaml
#   kubectl wait --for=condition=complete job/clfcert-shards --timeout=2h
#   kubectl apply -f - <<< "$(sed -n '/^# merge-job/,$p' scripts/shards/kubernetes.yaml)"
# The image must contain clfcert and the model and vehicle files (here under /data, on the
# same volume). JOB_COMPLETION_INDEX counts from 0; clfcert's parts from 1.
apiVersion: batch/v1
kind: Job
metadata:
  name: clfcert-shards
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: registry.example.com/clfcert:0.1.0
          resources: { requests: { cpu: "2" } }
          command: ["/bin/sh", "-c"]
          args:
            - >
              clfcert certify /data/model.onnx --vehicle /data/vehicle.toml -q
              --shard $((JOB_COMPLETION_INDEX + 1))/8 --threads 2
              --certificate /data/parts/part$((JOB_COMPLETION_INDEX + 1)).json;
              code=$?; [ $code -le 2 ] && exit 0 || exit $code
          volumeMounts: [{ name: data, mountPath: /data }]
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: clfcert-data }
---
# merge-job
apiVersion: batch/v1
kind: Job
metadata:
  name: clfcert-merge
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.com/clfcert:0.1.0
          command: ["/bin/sh", "-c"]
          args:
            - >
              clfcert merge /data/parts/part*.json -o /data/model.cert.json &&
              clfcert audit /data/model.cert.json --model /data/model.onnx
              --vehicle /data/vehicle.toml --with-z3
          volumeMounts: [{ name: data, mountPath: /data }]
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: clfcert-data }
