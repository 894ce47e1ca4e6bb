# Scale on CPU: rendering is CPU work on llvmpipe (and the CPU half of it on GPUs).
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: dot3d
spec:
  scaleTargetRef: {apiVersion: apps/v1, kind: Deployment, name: dot3d}
  minReplicas: 2
  maxReplicas: 20
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
