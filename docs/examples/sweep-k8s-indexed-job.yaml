# A sweep as a Kubernetes Indexed Job (docs/SWEEPS.md): pod K (JOB_COMPLETION_INDEX, 0 to N-1)
# runs shard K+1/N of the cases into /results/shards/K+1 on a shared volume; the second Job
# then joins the shards with sacm sweep-merge into /results/merged.
#
# The image must contain the sacm binary on its PATH (target/release/sacm copied to, say,
# /usr/local/bin/sacm) and a POSIX shell (/bin/sh). The sweep file comes from a ConfigMap
# mounted at /sweep; when the sweep's scenario is a .toml file, put it in the same ConfigMap
# (a relative scenario path is taken from the sweep file's folder). The PersistentVolumeClaim
# sacm-results must exist, ReadWriteMany when the pods may run on several nodes.
#
#   kubectl create configmap sacm-sweep --from-file=sweeps/thesis-cycle.toml
#   kubectl apply -f docs/examples/sweep-k8s-indexed-job.yaml -l step=shards
#   kubectl wait --for=condition=complete job/sacm-sweep --timeout=24h
#   kubectl apply -f docs/examples/sweep-k8s-indexed-job.yaml -l step=merge
#
# N = 8 here: keep `completions` and the /8 of --shard equal. A pod that fails is replaced
# by one with the same index, which resumes its shard (the cases done are skipped).
apiVersion: batch/v1
kind: Job
metadata:
  name: sacm-sweep
  labels:
    step: shards
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 8
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sacm
          image: registry.example.org/sacm:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              I=$((JOB_COMPLETION_INDEX + 1)) &&
              exec sacm sweep /sweep/thesis-cycle.toml --shard "$I/8" --jobs 4
              --out "/results/shards/$I"
          resources:
            requests:
              cpu: "4"
          volumeMounts:
            - { name: results, mountPath: /results }
            - { name: sweep, mountPath: /sweep, readOnly: true }
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: sacm-results
        - name: sweep
          configMap:
            name: sacm-sweep
---
apiVersion: batch/v1
kind: Job
metadata:
  name: sacm-sweep-merge
  labels:
    step: merge
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sacm
          image: registry.example.org/sacm:latest
          command: ["/bin/sh", "-c", "exec sacm sweep-merge /results/shards/* --out /results/merged"]
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: sacm-results
