# SNOFLO job service: `snoflo serve` on 0.0.0.0:8000 with its data directory on a volume.
# It answers Host names localhost, 127.0.0.1 and ::1 (a published port); reached by another
# name, give it: docker run -e SNOFLO_ALLOWED_HOSTS=snoflo.example.org ...
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    NUMBA_CACHE_DIR=/opt/snoflo/numba-cache \
    SNOFLO_DATA_DIR=/data \
    PATH=/opt/snoflo/venv/bin:$PATH

RUN groupadd --gid 10001 snoflo \
    && useradd --create-home --uid 10001 --gid 10001 snoflo \
    && mkdir -p /data /opt/snoflo/numba-cache \
    && chown 10001:10001 /data /opt/snoflo/numba-cache

WORKDIR /opt/snoflo/src
COPY pyproject.toml README.md ./
COPY solver ./solver
COPY storage ./storage
COPY service ./service
COPY docker/install.sh ./docker/install.sh

# install from pyproject and compile the kernels now, so that the first run starts warm
RUN sh docker/install.sh /opt/snoflo/venv /opt/snoflo/src \
    && chown -R 10001:10001 /opt/snoflo/numba-cache

USER 10001:10001
WORKDIR /home/snoflo
VOLUME ["/data"]
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/health', timeout=4).status != 200)"]
CMD ["snoflo", "serve", "--host", "0.0.0.0", "--port", "8000"]
