# AgenticSwarm service image: slim Python, non-root user, embedded defaults (no model weights).
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    AGENTICSWARM_HOST=0.0.0.0 \
    AGENTICSWARM_PORT=8000 \
    AGENTICSWARM_DATA_DIR=/data

RUN useradd --create-home --uid 10001 swarm && mkdir -p /data && chown swarm /data
WORKDIR /opt/agenticswarm
COPY pyproject.toml README.md ./
COPY app ./app
COPY scenarios ./scenarios
RUN pip install .

USER swarm
VOLUME ["/data"]
EXPOSE 8000
# The health check uses the Python already in the image (slim has no curl).
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import os, urllib.request; urllib.request.urlopen('http://127.0.0.1:' + os.environ.get('AGENTICSWARM_PORT', '8000') + '/healthz', timeout=4)"]
CMD ["agenticswarm", "serve"]
