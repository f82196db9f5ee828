# roadlux with PostgreSQL: two API replicas (no work done there) and two workers that share
# the jobs' work units. Start: `docker compose up --build`; replica A answers on
# 127.0.0.1:8080, replica B on 127.0.0.1:8081 (put a load balancer in front in production).
# Scale the workers with `docker compose up --scale worker=4`. See README "Replicas and
# workers" and docs/WORKERS.md.
x-roadlux: &roadlux
  build: .
  image: roadlux
  restart: unless-stopped
  environment:
    ROADLUX_DATABASE_URL: postgres://roadlux:roadlux@db:5432/roadlux
    ROADLUX_LOG_FORMAT: json
  depends_on:
    db:
      condition: service_healthy

services:
  db:
    image: postgres:17
    restart: unless-stopped
    environment:
      POSTGRES_USER: roadlux
      POSTGRES_PASSWORD: roadlux
      POSTGRES_DB: roadlux
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "roadlux", "-d", "roadlux"]
      interval: 5s
      timeout: 3s
      retries: 10

  api-a:
    <<: *roadlux
    command: ["serve", "--no-workers"]
    ports:
      - "127.0.0.1:8080:8080"

  api-b:
    <<: *roadlux
    command: ["serve", "--no-workers"]
    ports:
      - "127.0.0.1:8081:8080"

  worker:
    <<: *roadlux
    command: ["worker"]
    deploy:
      replicas: 2
    # no HTTP: the image's health check (GET /healthz) does not apply
    healthcheck:
      disable: true

volumes:
  pgdata:
