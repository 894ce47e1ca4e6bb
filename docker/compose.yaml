# One dot3d on port 8080:  docker compose -f docker/compose.yaml up --build
services:
  dot3d:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "8080:8080"
    environment:
      DOT3_WORKERS: "1"
      DOT3_QUEUE: "16"
    stop_grace_period: 30s
    restart: unless-stopped
