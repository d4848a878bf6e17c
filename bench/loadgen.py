"""Concurrent render clients that cost the machine next to nothing.

Each client is one thread with one keep-alive HTTP/1.1 connection over a plain socket, sending
its requests one after another; the request bytes are built before the clock starts. Fifty
httpx clients took a third of this 2-core machine's CPU (2.5 s of it for 200 renders), which the
server then did not have: the figure measured the client as much as the server.

``run(url, bodies_per_client) -> {"renders_per_s", "statuses", "seconds", "cores_busy",
"client_cores"}``: ``cores_busy`` is the whole machine's busy CPU during the run over its wall
time (from /proc/stat: on a shared VM it includes whatever else ran), ``client_cores`` this
process's own share of it.
"""

from __future__ import annotations

import concurrent.futures
import json
import os
import resource
import socket
import time
from urllib.parse import urlsplit


def _busy_seconds() -> float:
    """Seconds of CPU the whole machine has spent busy since boot (/proc/stat: all but idle
    and iowait)."""
    with open("/proc/stat") as f:
        fields = [int(x) for x in f.readline().split()[1:]]
    return (sum(fields) - fields[3] - fields[4]) / os.sysconf("SC_CLK_TCK")


def _own_seconds() -> float:
    use = resource.getrusage(resource.RUSAGE_SELF)
    return use.ru_utime + use.ru_stime


def _request(host: str, path: str, body: dict) -> bytes:
    data = json.dumps(body).encode()
    head = (
        f"POST {path} HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
        f"Content-Length: {len(data)}\r\n\r\n"
    )
    return head.encode() + data


def _exchange(sock: socket.socket, reader, request: bytes) -> tuple[int, dict[str, str]]:
    """Send one request, read its whole response: (status, headers). The server answers with
    a Content-Length (it never streams a render)."""
    sock.sendall(request)
    status = int(reader.readline().split()[1])
    headers = {}
    while (line := reader.readline()) not in (b"\r\n", b""):
        name, _, value = line.decode("latin-1").partition(":")
        headers[name.strip().lower()] = value.strip()
    reader.read(int(headers["content-length"]))
    return status, headers


def run(url: str, bodies: list[list[dict]], path: str = "/api/render") -> dict:
    """One client per list in ``bodies``, all at once; a 503 is counted, and its client waits a
    tenth of the Retry-After it names (which must be there) before its next request."""
    where = urlsplit(url)
    host, port = where.hostname or "127.0.0.1", where.port or 80
    requests = [[_request(f"{host}:{port}", path, b) for b in mine] for mine in bodies]

    def client(mine: list[bytes]) -> list[int]:
        got = []
        with socket.create_connection((host, port), timeout=120) as sock:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            reader = sock.makefile("rb")
            for request in mine:
                status, headers = _exchange(sock, reader, request)
                got.append(status)
                if status == 503:
                    time.sleep(float(headers["retry-after"]) / 10)
        return got

    statuses: dict[int, int] = {}
    busy, own, t = _busy_seconds(), _own_seconds(), time.perf_counter()
    with concurrent.futures.ThreadPoolExecutor(len(requests)) as pool:
        for got in pool.map(client, requests):
            for status in got:
                statuses[status] = statuses.get(status, 0) + 1
    seconds = time.perf_counter() - t
    return {
        "clients": len(requests),
        "renders_per_s": statuses.get(200, 0) / seconds,
        "statuses": statuses,
        "seconds": seconds,
        "cores_busy": (_busy_seconds() - busy) / seconds,
        "client_cores": (_own_seconds() - own) / seconds,
    }
