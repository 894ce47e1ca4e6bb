# kubectl apply -k docker/k8s   (the software-rendering deployment, its Service, HPA and Redis)
resources:
  - redis.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
