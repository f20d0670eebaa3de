# One image for the API and the worker (team deployment; see docker-compose.yml).
FROM python:3.11-slim
RUN apt-get update && apt-get install -y --no-install-recommends nodejs npm curl \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /app
COPY pyproject.toml constraints.txt README.md ./
COPY backend backend
COPY worker worker
RUN pip install --no-cache-dir -c constraints.txt .
COPY frontend frontend
RUN cd frontend && npm ci --no-audit --no-fund
COPY migrations migrations
COPY alembic.ini ./
COPY examples examples
ENV RINGWHIRL_VAR_DIR=/data NUMBA_CACHE_DIR=/data/numba_cache
EXPOSE 8000
CMD ["ringwhirl", "serve", "--host", "0.0.0.0", "--port", "8000"]
