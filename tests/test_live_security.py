"""The live viewer answers only requests addressed to a loopback name (DNS rebinding).

Unit tests of the Host and Origin checks, then a live server (started as in
tests/test_playback.py) sent raw HTTP and websocket-upgrade requests: a loopback Host is served,
a foreign Host or Origin gets 403 with a plain-text reason, and no websocket is opened.
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time

import pytest
from conftest import wait_for_port

from hoctl.viz.meshcat import play_live
from hoctl.viz.meshcat.live import _loopback_host, _loopback_origin, _refusal

PORT = 7000
WS_KEY = "dGhlIHNhbXBsZSBub25jZQ=="  # RFC 6455's sample key


# ------------------------------------------------------------------------------ the checks
@pytest.mark.parametrize(
    "host",
    [
        "localhost",
        f"localhost:{PORT}",
        f"LocalHost:{PORT}",
        "127.0.0.1",
        f"127.0.0.1:{PORT}",
        "127.1.2.3",
        f"127.255.255.254:{PORT}",
        "[::1]",
        f"[::1]:{PORT}",
    ],
)
def test_loopback_hosts_are_accepted(host):
    assert _loopback_host(host, PORT)


@pytest.mark.parametrize(
    "host",
    [
        "evil.com",
        f"evil.com:{PORT}",
        "localhost.evil.com",
        f"localhost.evil.com:{PORT}",
        "127.0.0.1.evil.com",
        "evil.localhost",
        f"localhost:{PORT + 1}",
        f"127.0.0.1:{PORT + 1}",
        f"[::1]:{PORT + 1}",
        f"localhost:0{PORT}",  # the port as written, not its value
        "localhost:",
        f"localhost:{PORT}:{PORT}",
        "",
        " ",
        "0.0.0.0",
        "10.0.0.1",
        "128.0.0.1",
        "127.1",  # shorthand
        "127.0.0.01",  # a leading zero (octal to some resolvers)
        "2130706433",  # 127.0.0.1 as one number
        "0x7f.0.0.1",
        "\u0661\u0662\u0667.0.0.1",  # Arabic-Indic digits
        "[::1]x",
        "[::1",
        "::1",
        "[::2]",
        "[::ffff:127.0.0.1]",
        "[::1%lo]",
        "user@localhost",
        "localhost/",
        "localhost, evil.com",
    ],
)
def test_other_hosts_are_refused(host):
    assert not _loopback_host(host, PORT)


@pytest.mark.parametrize(
    "origin", [f"http://localhost:{PORT}", f"http://127.0.0.1:{PORT}", f"http://[::1]:{PORT}"]
)
def test_loopback_origins_are_accepted(origin):
    assert _loopback_origin(origin, PORT)


def test_an_origin_without_port_is_this_server_only_on_port_80():
    assert _loopback_origin("http://localhost", 80)
    assert not _loopback_origin("http://localhost", PORT)


@pytest.mark.parametrize(
    "origin",
    [
        "http://evil.com",
        f"http://evil.com:{PORT}",
        "null",
        "",
        f"http://localhost:{PORT + 1}",
        f"http://localhost.evil.com:{PORT}",
        f"https://localhost:{PORT}",  # this server speaks plain http
        f"ws://localhost:{PORT}",
        f"file://localhost:{PORT}",
        f"http://localhost:{PORT}/",  # an origin has no path
        f"localhost:{PORT}",
        f"http://user@localhost:{PORT}",
        "http://localhost",  # port 80: another local server's page
        "http://127.0.0.1",
    ],
)
def test_other_origins_are_refused(origin):
    assert not _loopback_origin(origin, PORT)


def _headers(*pairs: tuple[str, str]):
    from tornado.httputil import HTTPHeaders

    headers = HTTPHeaders()
    for name, value in pairs:
        headers.add(name, value)
    return headers


def test_refusal_needs_one_loopback_host_and_a_loopback_origin_when_sent():
    host = ("Host", f"127.0.0.1:{PORT}")
    assert _refusal(_headers(host), PORT) is None
    assert _refusal(_headers(host, ("Origin", f"http://localhost:{PORT}")), PORT) is None
    assert "Host" in _refusal(_headers(), PORT)  # HTTP/1.0 without a Host header
    assert "Host" in _refusal(_headers(("Host", "evil.com")), PORT)
    assert "Host" in _refusal(_headers(host, ("Host", "evil.com")), PORT)
    assert "Host" in _refusal(_headers(host, host), PORT)
    for origin in ("http://evil.com", "null"):
        assert "Origin" in _refusal(_headers(host, ("Origin", origin)), PORT)
    two = _headers(host, ("Origin", f"http://localhost:{PORT}"), ("Origin", "http://evil.com"))
    assert "Origin" in _refusal(two, PORT)
    old = _headers(host, ("Sec-WebSocket-Origin", "http://evil.com"))
    assert "Sec-WebSocket-Origin" in _refusal(old, PORT)


# ------------------------------------------------------------------------------ a live server
@pytest.fixture(scope="module")
def paper_run():
    from hoctl.paper import paper_scenario

    return paper_scenario(T=0.5).run("pd")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def _live(results, timeout: float):
    """Run :func:`play_live` in a thread (as tests/test_playback.py does); yield its port and
    ``{"error": ...}`` (filled when it returns); wait for it to end and its server to go."""
    port = _free_port()
    out: dict = {}

    def run():
        try:
            out["stats"] = play_live(results, port=port, timeout=timeout, log=None)
        except BaseException as exc:
            out["error"] = exc

    thread = threading.Thread(target=run, name="test-live-security")
    thread.start()
    try:
        wait_for_port(port)
        yield port, out
    finally:
        thread.join(60)
    assert not thread.is_alive(), "the live session did not end"
    assert not [t for t in threading.enumerate() if t.name == "hoctl-meshcat"], "server thread"
    with socket.socket() as s:  # the server is gone
        assert s.connect_ex(("127.0.0.1", port)) != 0


def _answer(s: socket.socket, head: list[str]) -> tuple[int, dict[str, str], bytes]:
    """Send a request's ``head`` lines on the connected socket ``s``; return the answer's status,
    headers (lower-case names) and body (``Content-Length`` bytes; none for HEAD)."""
    s.sendall(("\r\n".join(head) + "\r\n\r\n").encode("latin-1"))
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = s.recv(65536)
        assert chunk, f"the connection closed before the answer's head: {data!r}"
        data += chunk
    top, _, body = data.partition(b"\r\n\r\n")
    status_line, *lines = top.decode("latin-1").split("\r\n")
    headers = {k.strip().lower(): v.strip() for k, _, v in (x.partition(":") for x in lines)}
    size = 0 if head[0].startswith("HEAD ") else int(headers.get("content-length", "0"))
    while len(body) < size:
        chunk = s.recv(65536)
        assert chunk, "the connection closed before the answer's body"
        body += chunk
    return int(status_line.split()[1]), headers, body


def _exchange(port: int, head: list[str]) -> tuple[int, dict[str, str], bytes]:
    """:func:`_answer` on a new connection to 127.0.0.1:``port``."""
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        return _answer(s, head)


def _get(port: int, *fields: str, version: str = "HTTP/1.1") -> tuple[int, dict, bytes]:
    return _exchange(port, [f"GET /static/ {version}", *fields, "Connection: close"])


def _upgrade_head(*fields: str) -> list[str]:
    return [
        "GET / HTTP/1.1",
        *fields,
        "Upgrade: websocket",
        "Connection: Upgrade",
        f"Sec-WebSocket-Key: {WS_KEY}",
        "Sec-WebSocket-Version: 13",
    ]


def _upgrade(port: int, *fields: str) -> tuple[int, dict, bytes]:
    return _exchange(port, _upgrade_head(*fields))


def _refused(answer: tuple[int, dict, bytes], header: str) -> None:
    status, headers, body = answer
    assert status == 403, answer
    assert headers["content-type"].startswith("text/plain"), headers
    assert body.startswith(b"Forbidden: ") and header.encode() in body, body
    assert b"<" not in body  # no page, no scene


@pytest.mark.slow
def test_live_viewer_serves_loopback_hosts_only(paper_run):
    with _live(paper_run, timeout=6) as (port, out):
        for host in (f"127.0.0.1:{port}", f"localhost:{port}", "localhost"):
            status, _, page = _get(port, f"Host: {host}")
            assert status == 200 and b"<html" in page.lower(), (host, status)
        ok = f"Host: 127.0.0.1:{port}"
        status, _, _ = _get(port, ok, f"Origin: http://127.0.0.1:{port}")
        assert status == 200
        for host in ("evil.com", f"evil.com:{port}", f"localhost:{port + 1}"):
            _refused(_get(port, f"Host: {host}"), "Host")
        _refused(_get(port, version="HTTP/1.0"), "Host")  # no Host header
        for origin in ("http://evil.com", f"http://evil.com:{port}", "null"):
            _refused(_get(port, ok, f"Origin: {origin}"), "Origin")
        # the websocket upgrade: refused on a foreign Host (a rebound name) or Origin
        _refused(
            _upgrade(port, f"Host: evil.com:{port}", f"Origin: http://evil.com:{port}"), "Host"
        )
        _refused(_upgrade(port, f"Host: evil.com:{port}"), "Host")
        _refused(_upgrade(port, ok, "Origin: http://evil.com"), "Origin")
        _refused(_upgrade(port, ok, "Origin: null"), "Origin")
        # a path the server does not have, or another method: the same 403, not a 404 or 405
        for line in ("GET /nothing HTTP/1.1", "HEAD /static/ HTTP/1.1", "PROPFIND / HTTP/1.1"):
            status, _, _ = _exchange(port, [line, "Host: evil.com", "Connection: close"])
            assert status == 403, line
    # no websocket was opened: the viewer still waited for a browser
    assert "no browser connected" in str(out.get("error")), out


@pytest.mark.slow
def test_live_viewer_opens_a_websocket_for_a_loopback_page(paper_run):
    with _live(paper_run, timeout=6) as (port, out):
        fields = (f"Host: 127.0.0.1:{port}", f"Origin: http://127.0.0.1:{port}")
        with socket.create_connection(("127.0.0.1", port), timeout=10) as ws:
            status, headers, _ = _answer(ws, _upgrade_head(*fields))
            assert status == 101 and headers["upgrade"].lower() == "websocket", (status, headers)
            # this client never answers the viewer's capture request: the session ends on that
            deadline = time.monotonic() + 60
            while not out and time.monotonic() < deadline:
                time.sleep(0.05)
    assert "did not load the scene" in str(out.get("error")), out
