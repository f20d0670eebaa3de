# Team deployment: API, workers, Redis and PostgreSQL. Needs a Docker engine.
# Scale workers with `docker compose up -d --scale worker=4`; on other machines, run the same
# image with `ringwhirl worker` and the same RINGWHIRL_DATABASE_URL / RINGWHIRL_BROKER_URL.
x-ringwhirl-env: &ringwhirl-env
  RINGWHIRL_DATABASE_URL: postgresql+psycopg://ringwhirl:ringwhirl@postgres:5432/ringwhirl
  RINGWHIRL_BROKER_URL: redis://redis:6379/0
  RINGWHIRL_VAR_DIR: /data

services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_USER: ringwhirl
      POSTGRES_PASSWORD: ringwhirl
      POSTGRES_DB: ringwhirl
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U ringwhirl -d ringwhirl"]
      interval: 5s
      timeout: 3s
      retries: 20

  redis:
    image: redis:7
    command: ["redis-server", "--appendonly", "yes"]
    volumes:
      - redisdata:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 20

  api:
    build: .
    environment: *ringwhirl-env
    command: ["sh", "-c", "ringwhirl db upgrade && ringwhirl serve --host 0.0.0.0 --port 8000"]
    ports:
      - "8000:8000"
    volumes:
      - appdata:/data
    depends_on:
      postgres: {condition: service_healthy}
      redis: {condition: service_healthy}
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8000/health"]
      interval: 10s
      timeout: 5s
      retries: 12

  worker:
    build: .
    environment: *ringwhirl-env
    command: ["ringwhirl", "worker", "--concurrency", "2"]
    volumes:
      - appdata:/data
    depends_on:
      api: {condition: service_healthy}
    healthcheck:
      test: ["CMD-SHELL", "celery -A worker.celery_app:celery_app inspect ping -d celery@$$HOSTNAME -t 5 || exit 1"]
      interval: 30s
      timeout: 15s
      retries: 5
    stop_grace_period: 60s

volumes:
  pgdata:
  redisdata:
  appdata:
