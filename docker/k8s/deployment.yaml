# dot3d replicas (software rendering, Mesa llvmpipe). Async jobs in Redis (redis.yaml, or point
# DOT3_JOBS_REDIS at a managed Redis 6.2+).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: dot3d
  labels: {app: dot3d}
spec:
  replicas: 2
  selector:
    matchLabels: {app: dot3d}
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxUnavailable: 0, maxSurge: 1}
  template:
    metadata:
      labels: {app: dot3d}
    spec:
      # Longer than dot3d's drain deadline (DOT3_DRAIN_TIMEOUT_MS) plus a request timeout, so a
      # terminating pod finishes what it has; Redis jobs it had not finished are taken by others.
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: dot3d
          image: dot3:latest          # docker build -f docker/Dockerfile -t dot3 .
          imagePullPolicy: IfNotPresent
          ports:
            - {name: http, containerPort: 8080}
          env:
            - {name: DOT3_LISTEN, value: "0.0.0.0:8080"}
            - {name: DOT3_WORKERS, value: "1"}
            - {name: DOT3_QUEUE, value: "16"}
            - {name: DOT3_DRAIN_TIMEOUT_MS, value: "20000"}
            - {name: DOT3_JOBS_REDIS, value: "redis://dot3-redis:6379/0"}
            - {name: DOT3_JOBS_VISIBILITY_SECONDS, value: "60"}
            - name: DOT3_REPLICA
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            # Optional bearer token for /v1/*:
            # - name: DOT3_TOKEN
            #   valueFrom: {secretKeyRef: {name: dot3-token, key: token}}
          readinessProbe:             # a render context works and Redis answers
            httpGet: {path: /readyz, port: http}
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          livenessProbe:              # the process serves HTTP
            httpGet: {path: /healthz, port: http}
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            preStop:                  # let the Service stop routing here before draining
              exec: {command: ["sleep", "5"]}
          resources:
            # llvmpipe renders on the CPU: one worker uses about two cores while it draws.
            requests: {cpu: "1", memory: 1Gi}
            limits: {cpu: "2", memory: 3Gi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: ["ALL"]}
          volumeMounts:
            - {name: tmp, mountPath: /tmp}
      volumes:
        - name: tmp
          emptyDir: {}
