# dot3 scaled out: nginx on port 8080 in front of N dot3d replicas, async jobs in Redis.
#   docker compose -f docker/compose.yaml up --build --scale dot3d=4
# nginx finds the replicas through Docker's DNS (re-resolved every 5 s, so scaling up or down
# while running works); only nginx publishes a port. Stopping a replica drains it (SIGTERM, up to
# DOT3_DRAIN_TIMEOUT_MS) and its unfinished async jobs are taken by the others.
services:
  nginx:
    image: nginx:1.28-alpine   # 1.27.3+ for "resolve" on upstream servers
    ports:
      - "8080:8080"
    volumes:
      - ./nginx/dot3d.conf:/etc/nginx/conf.d/default.conf:ro
    depends_on:
      dot3d:
        condition: service_healthy
    restart: unless-stopped

  dot3d:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    environment:
      DOT3_WORKERS: "1"
      DOT3_QUEUE: "16"
      DOT3_JOBS_REDIS: "redis://redis:6379/0"
      DOT3_JOBS_VISIBILITY_SECONDS: "60"
      DOT3_DRAIN_TIMEOUT_MS: "20000"
    expose:
      - "8080"
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/readyz"]
      interval: 5s
      timeout: 3s
      start_period: 10s
      retries: 3
    stop_grace_period: 30s     # longer than the drain deadline
    depends_on:
      redis:
        condition: service_healthy
    restart: unless-stopped

  redis:
    image: redis:7-alpine      # 6.2+ for XAUTOCLAIM
    command: ["redis-server", "--appendonly", "yes", "--maxmemory-policy", "noeviction"]
    volumes:
      - redis-data:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 5
    restart: unless-stopped

volumes:
  redis-data:
