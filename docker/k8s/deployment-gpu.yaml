# Optional GPU variant: dot3d on NVIDIA GPUs through EGL's device platform. Needs the NVIDIA
# device plugin (nvidia.com/gpu) and an image whose libglvnd finds the NVIDIA EGL vendor library
# (the NVIDIA container toolkit mounts it with NVIDIA_DRIVER_CAPABILITIES=graphics).
#   kubectl apply -f deployment-gpu.yaml   (alongside service.yaml: same app label)
apiVersion: apps/v1
kind: Deployment
metadata:
  name: dot3d-gpu
  labels: {app: dot3d}
spec:
  replicas: 1
  selector:
    matchLabels: {app: dot3d, renderer: gpu}
  template:
    metadata:
      labels: {app: dot3d, renderer: gpu}
    spec:
      terminationGracePeriodSeconds: 45
      containers:
        - name: dot3d
          image: dot3:latest
          ports:
            - {name: http, containerPort: 8080}
          env:
            - {name: DOT3_LISTEN, value: "0.0.0.0:8080"}
            - {name: DOT3_WORKERS, value: "2"}
            - {name: DOT3_EGL_PLATFORM, value: "device"}   # a hardware EGL device, not llvmpipe
            - {name: DOT3_EGL_DEVICE, value: "0"}
            - {name: NVIDIA_DRIVER_CAPABILITIES, value: "graphics,utility"}
            - {name: DOT3_JOBS_REDIS, value: "redis://dot3-redis:6379/0"}
            - name: DOT3_REPLICA
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
          readinessProbe:
            httpGet: {path: /readyz, port: http}
            periodSeconds: 5
          livenessProbe:
            httpGet: {path: /healthz, port: http}
            initialDelaySeconds: 10
            periodSeconds: 10
          resources:
            requests: {cpu: "1", memory: 2Gi, nvidia.com/gpu: 1}
            limits: {cpu: "4", memory: 6Gi, nvidia.com/gpu: 1}
      tolerations:
        - {key: nvidia.com/gpu, operator: Exists, effect: NoSchedule}
