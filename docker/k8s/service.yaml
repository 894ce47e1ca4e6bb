apiVersion: v1
kind: Service
metadata:
  name: dot3d
  labels: {app: dot3d}
spec:
  selector: {app: dot3d}
  ports:
    - {name: http, port: 80, targetPort: http}
