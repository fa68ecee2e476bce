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
# The HTTP service (`agenticswarm serve`, GET /healthz) is issue 7; until it lands the image plans the demo.
CMD ["agenticswarm", "demo", "warehouse"]
