# A sweep as a Kubernetes Indexed Job: one pod per shard, all writing to
# one shared volume, and a merge Job beside it.
#
#   kubectl apply -f ci/sweep/kubernetes.yaml
#   kubectl wait --for=condition=complete --timeout=72h job/rig-merge
#
# Kubernetes has no job dependencies, so the merge Job waits for the
# shards itself: each shard leaves a `done` marker on the shared volume,
# and the merge starts once all COUNT are there. Edit COUNT (in both Jobs
# and `completions`), the image and the volume claim. The image is any
# image with the `rig` binary (cargo build --release) on its PATH and the
# repository's scenarios/ and sweeps/ at /rig.
apiVersion: batch/v1
kind: Job
metadata:
  name: rig-sweep
  labels: { step: sweep }
spec:
  completionMode: Indexed
  completions: 44
  parallelism: 44
  backoffLimit: 20          # a preempted shard resumes past its finished runs
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: shard
          image: registry.example.com/emergent-rig:latest
          workingDir: /rig
          env:
            - { name: COUNT, value: "44" }
            - { name: SWEEP, value: sweeps/emergence-full.toml }
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -e
              i=$((JOB_COMPLETION_INDEX + 1))
              rig sweep "$SWEEP" --out /data/shard-$i --shard $i/$COUNT --jobs 2 --quiet
              touch /data/shard-$i/done
          resources:
            requests: { cpu: "2", memory: 2Gi }
          volumeMounts: [{ name: data, mountPath: /data }]
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: rig-sweep-data }
---
apiVersion: batch/v1
kind: Job
metadata:
  name: rig-merge
  labels: { step: merge }
spec:
  backoffLimit: 3
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: merge
          image: registry.example.com/emergent-rig:latest
          workingDir: /rig
          env:
            - { name: COUNT, value: "44" }
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -e
              until [ "$(ls /data/shard-*/done 2>/dev/null | wc -l)" -ge "$COUNT" ]; do sleep 60; done
              rig merge /data/shard-* --out /data/report
          volumeMounts: [{ name: data, mountPath: /data }]
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: rig-sweep-data }
