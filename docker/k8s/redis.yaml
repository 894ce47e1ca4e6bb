# The job store's Redis: one instance with an append-only file, enough for the queue, statuses
# and results (which expire). For production prefer a managed Redis 6.2+ or an operator with
# replication; then change DOT3_JOBS_REDIS in deployment.yaml and drop this file.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: dot3-redis
spec:
  serviceName: dot3-redis
  replicas: 1
  selector:
    matchLabels: {app: dot3-redis}
  template:
    metadata:
      labels: {app: dot3-redis}
    spec:
      containers:
        - name: redis
          image: redis:7-alpine
          args: ["--appendonly", "yes", "--maxmemory-policy", "noeviction"]
          ports:
            - {name: redis, containerPort: 6379}
          readinessProbe:
            exec: {command: ["redis-cli", "ping"]}
            periodSeconds: 5
          resources:
            requests: {cpu: 100m, memory: 256Mi}
            limits: {cpu: "1", memory: 1Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
  volumeClaimTemplates:
    - metadata: {name: data}
      spec:
        accessModes: ["ReadWriteOnce"]
        resources: {requests: {storage: 2Gi}}
---
apiVersion: v1
kind: Service
metadata:
  name: dot3-redis
spec:
  selector: {app: dot3-redis}
  ports:
    - {name: redis, port: 6379, targetPort: redis}
