#!/usr/bin/env python3
"""Loads report pages in headless Chromium through the DevTools protocol and checks them.

usage: check_pages.py --screenshots DIR [--sort-table] PAGE.html ...

For every page: it loads from file:// with no request leaving the machine, its console shows no
error (no exception, no console.error, no failed load), every <img> has naturalWidth > 0, and a
screenshot is written. With --sort-table (the batch page): clicking the "faces in" header sorts the
rows by that column ascending, clicking again descending, and the outcome filter hides the other
rows. Exit 0 when every check passed, 1 otherwise (chromium missing included). Python's standard
library only: a minimal WebSocket client speaks to Chromium.
"""
import base64
import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-extensions", "--disable-default-apps", "--mute-audio", "--window-size=1280,1600",
         "--remote-debugging-port=0"]


class WebSocket:
    """Text frames over one TCP connection (RFC 6455, client side: frames masked)."""

    def __init__(self, url):
        assert url.startswith("ws://")
        host_port, path = url[5:].split("/", 1)
        host, port = host_port.split(":")
        self.sock = socket.create_connection((host, int(port)), timeout=60)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{path} HTTP/1.1\r\nHost: {host_port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise RuntimeError("DevTools closed the connection during the handshake")
            head += chunk
        status = head.split(b"\r\n", 1)[0]
        if b" 101 " not in status:
            raise RuntimeError("DevTools refused the WebSocket: " + status.decode(errors="replace"))
        self.buffer = head.split(b"\r\n\r\n", 1)[1]

    def send(self, text):
        data = text.encode()
        header = bytes([0x81])
        n = len(data)
        if n < 126:
            header += bytes([0x80 | n])
        elif n < 65536:
            header += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            header += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        self.sock.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def _read(self, n):
        while len(self.buffer) < n:
            chunk = self.sock.recv(1 << 20)
            if not chunk:
                raise RuntimeError("DevTools closed the connection")
            self.buffer += chunk
        out, self.buffer = self.buffer[:n], self.buffer[n:]
        return out

    def receive(self):
        message = b""
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            mask = self._read(4) if b1 & 0x80 else None
            payload = self._read(n)
            if mask:
                payload = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
            opcode = b0 & 0x0F
            if opcode == 8:
                raise RuntimeError("DevTools closed the WebSocket")
            if opcode in (9, 10):  # ping / pong: not expected from Chromium, ignored
                continue
            message += payload
            if b0 & 0x80:
                return message.decode()


class Page:
    def __init__(self, ws):
        self.ws, self.next_id, self.events = ws, 0, []

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.receive())
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def wait_for(self, method, seconds=60):
        deadline = time.time() + seconds
        while time.time() < deadline:
            for i, e in enumerate(self.events):
                if e.get("method") == method:
                    return self.events.pop(i)
            self.events.append(json.loads(self.ws.receive()))
        raise RuntimeError(f"no {method} within {seconds} s")

    def evaluate(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"script failed: {r['exceptionDetails']}")
        return r["result"].get("value")


def start_chromium(profile):
    exe = shutil.which("chromium")
    if not exe:
        print("FAIL: chromium is not installed: the browser test needs Debian's 'chromium' package "
              "(scripts/install-deps.sh installs it)", file=sys.stderr)
        sys.exit(1)
    proc = subprocess.Popen([exe, *FLAGS, f"--user-data-dir={profile}", "about:blank"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline:
        line = proc.stderr.readline()
        if not line and proc.poll() is not None:
            break
        if "DevTools listening on " in line:
            url = line.split("DevTools listening on ", 1)[1].strip()
            return proc, url.split("/devtools/")[0].replace("ws://", "http://")
    proc.kill()
    print("FAIL: chromium started but gave no DevTools address", file=sys.stderr)
    sys.exit(1)


SORT_CHECK = r"""
(() => {
  const t = document.getElementById('models');
  const head = Array.from(t.tHead.rows[0].cells);
  const col = head.findIndex(c => c.textContent.trim().startsWith('faces in'));
  if (col < 0) return {ok: false, why: 'no "faces in" column'};
  const values = () => Array.from(t.tBodies[0].rows).map(r => {
    const c = r.cells[col]; const v = c.getAttribute('data-v') ?? c.textContent; return v === '' ? null : Number(v); });
  const names = () => Array.from(t.tBodies[0].rows).map(r => r.cells[1].textContent);
  const before = names();
  head[col].click();
  const up = values().filter(v => v !== null), upNames = names();
  head[col].click();
  const down = values().filter(v => v !== null);
  const sortedUp = up.every((v, i) => i === 0 || up[i - 1] <= v);
  const sortedDown = down.every((v, i) => i === 0 || down[i - 1] >= v);
  const f = document.getElementById('outcome');
  f.value = 'failed'; f.dispatchEvent(new Event('change'));
  const shown = Array.from(t.tBodies[0].rows).filter(r => r.style.display !== 'none');
  const filtered = shown.length > 0 && shown.every(r => r.getAttribute('data-outcome') === 'failed') &&
                   shown.length < t.tBodies[0].rows.length;
  f.value = ''; f.dispatchEvent(new Event('change'));
  return {ok: sortedUp && sortedDown && up.length >= 2 && JSON.stringify(before) !== JSON.stringify(upNames) && filtered,
          before, upNames, up, down, filtered};
})()
"""


def check_page(page, path, shots, sort_table):
    failures = []
    page.events.clear()
    url = "file://" + os.path.abspath(path)
    page.call("Page.navigate", url=url)
    page.wait_for("Page.loadEventFired")
    time.sleep(0.3)  # let late console messages arrive
    page.evaluate("1")
    for e in page.events:
        m, p = e.get("method"), e.get("params", {})
        if m == "Runtime.exceptionThrown":
            failures.append(f"exception: {p['exceptionDetails'].get('text')} {p['exceptionDetails'].get('exception', {}).get('description', '')}")
        elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            failures.append("console.error: " + " ".join(str(a.get("value", a.get("description"))) for a in p.get("args", [])))
        elif m == "Log.entryAdded" and p["entry"].get("level") == "error":
            failures.append(f"log error: {p['entry'].get('text')} {p['entry'].get('url', '')}")
        elif m == "Network.requestWillBeSent":
            u = p["request"]["url"]
            if not u.startswith(("file:", "data:", "about:")):
                failures.append("a request left the machine: " + u)
    images = page.evaluate("Array.from(document.images).map(i => [i.getAttribute('src'), i.complete, i.naturalWidth])")
    if not images:
        failures.append("the page has no image")
    for src, complete, width in images:
        if not complete or width <= 0:
            failures.append(f"image did not load: {src}")
    shot = page.call("Page.captureScreenshot", format="png", captureBeyondViewport=True)
    png = base64.b64decode(shot["data"])
    out = os.path.join(shots, os.path.basename(path).replace(".html", ".png"))
    with open(out, "wb") as f:
        f.write(png)
    if not png.startswith(b"\x89PNG") or len(png) < 1000:
        failures.append("the screenshot is not a picture")
    if sort_table:
        r = page.evaluate(SORT_CHECK)
        if not r or not r.get("ok"):
            failures.append(f"sorting / filtering the table failed: {r}")
    print(f"{'ok  ' if not failures else 'FAIL'} {path}: {len(images)} images, screenshot {out} ({len(png)} bytes)")
    for f in failures:
        print("     " + f)
    return not failures


def main(argv):
    shots, sort_table, pages = None, False, []
    i = 0
    while i < len(argv):
        if argv[i] == "--screenshots":
            shots, i = argv[i + 1], i + 2
        elif argv[i] == "--sort-table":
            sort_table, i = True, i + 1
        else:
            pages.append((argv[i], sort_table))
            sort_table, i = False, i + 1
    if not shots or not pages:
        print(__doc__, file=sys.stderr)
        return 1
    for p, _ in pages:
        if not os.path.isfile(p):
            print(f"FAIL: {p}: no such page", file=sys.stderr)
            return 1
    os.makedirs(shots, exist_ok=True)
    profile = tempfile.mkdtemp(prefix="gravifix-chromium-")
    proc, http = start_chromium(profile)
    try:
        targets = json.load(urllib.request.urlopen(http + "/json/list", timeout=30))
        ws_url = next(t["webSocketDebuggerUrl"] for t in targets if t.get("type") == "page")
        page = Page(WebSocket(ws_url))
        for domain in ("Page", "Runtime", "Log", "Network"):
            page.call(domain + ".enable")
        ok = all([check_page(page, p, shots, s) for p, s in pages])
    finally:
        proc.kill()
        proc.wait()
        shutil.rmtree(profile, ignore_errors=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
