"""Headless Chromium driven through chromedriver's WebDriver HTTP protocol (python3 standard
library only), and a small PNG reader for checking screenshots. Used by test_viewer.py."""
import base64
import json
import os
import shutil
import socket
import struct
import subprocess
import tempfile
import time
import urllib.error
import urllib.request
import zlib


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def find_chromium():
    """(chromium binary, chromedriver) or None. Debian's /usr/bin/chromium is a wrapper script:
    chromedriver is given the real binary."""
    driver = shutil.which("chromedriver")
    for binary in ("/usr/lib/chromium/chromium", shutil.which("chromium"),
                   shutil.which("chromium-browser"), shutil.which("google-chrome")):
        if binary and os.path.exists(binary) and driver:
            return binary, driver
    return None


class Browser:
    def __init__(self, binary, driver, width=1400, height=900):
        self.port = free_port()
        self.profile = tempfile.mkdtemp(prefix="mcpc-viewer-chromium-")
        self.process = subprocess.Popen([driver, f"--port={self.port}"],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.base = f"http://127.0.0.1:{self.port}"
        deadline = time.time() + 20
        while True:
            try:
                if self._call("GET", "/status")["value"].get("ready"):
                    break
            except (urllib.error.URLError, ConnectionError, OSError):
                pass
            if time.time() > deadline:
                self.close()
                raise RuntimeError("chromedriver did not start")
            time.sleep(0.1)
        args = ["--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                # no background networking: the page must work offline
                "--disable-background-networking", "--disable-component-update",
                "--disable-default-apps", "--disable-sync", "--disable-extensions",
                "--no-first-run", "--no-default-browser-check", "--metrics-recording-only",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                f"--window-size={width},{height}", f"--user-data-dir={self.profile}"]
        capabilities = {"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": binary, "args": args},
            "goog:loggingPrefs": {"browser": "ALL"}}}}
        self.session = self._call("POST", "/session", capabilities)["value"]["sessionId"]

    def _call(self, method, path, body=None, timeout=60):
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(self.base + path, data=data, method=method,
                                         headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(request, timeout=timeout) as response:
                return json.loads(response.read())
        except urllib.error.HTTPError as error:
            raise RuntimeError(f"webdriver {method} {path}: {error.read().decode()[:2000]}")

    def _session(self, method, path, body=None):
        return self._call(method, f"/session/{self.session}{path}", body)["value"]

    def open(self, url):
        self._session("POST", "/url", {"url": url})

    def run(self, script, *args):
        return self._session("POST", "/execute/sync", {"script": script, "args": list(args)})

    def wait_for(self, script, timeout_s=30):
        deadline = time.time() + timeout_s
        while time.time() < deadline:
            value = self.run(script)
            if value:
                return value
            time.sleep(0.2)
        raise RuntimeError(f"timed out waiting for: {script}")

    def console(self):
        """Browser console entries since the last call: [{level, message}]."""
        try:
            return self._session("POST", "/se/log", {"type": "browser"})
        except RuntimeError:
            return []

    def screenshot(self, css_selector=None):
        """PNG of the window, or of the element `css_selector` selects."""
        if css_selector is None:
            return base64.b64decode(self._session("GET", "/screenshot"))
        element = self._session("POST", "/element", {"using": "css selector", "value": css_selector})
        element_id = next(iter(element.values()))
        return base64.b64decode(self._session("GET", f"/element/{element_id}/screenshot"))

    def close(self):
        try:
            if getattr(self, "session", None):
                self._call("DELETE", f"/session/{self.session}", timeout=20)
        except Exception:
            pass
        self.process.terminate()
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
        shutil.rmtree(self.profile, ignore_errors=True)


def read_png(data):
    """(width, height, rows of (r, g, b) tuples) of an 8-bit RGB or RGBA, non-interlaced PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", chunk)
        elif kind == b"IDAT":
            idat += chunk
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    assert depth == 8 and colour in (2, 6) and interlace == 0, f"unsupported PNG {header}"
    channels = 3 if colour == 2 else 4
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, previous, pos = [], bytearray(stride), 0
    for _ in range(height):
        kind, line = raw[pos], bytearray(raw[pos + 1:pos + 1 + stride])
        pos += 1 + stride
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = previous[i]
            c = previous[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x * channels:x * channels + 3]) for x in range(width)])
        previous = line
    return width, height, rows


def pixels(png):
    """(width, height, rows of (r, g, b)); with Pillow when it is there (faster)."""
    try:
        import io
        from PIL import Image
        image = Image.open(io.BytesIO(png)).convert("RGB")
        w, h = image.size
        data = list(image.getdata())
        return w, h, [data[y * w:(y + 1) * w] for y in range(h)]
    except ImportError:
        return read_png(png)


def image_stats(png):
    """Distinct colours and the fraction of pixels unlike the image's most common colour."""
    w, h, rows = pixels(png)
    counts = {}
    for y in range(0, h, 2):
        for x in range(0, w, 2):
            counts[rows[y][x]] = counts.get(rows[y][x], 0) + 1
    total = sum(counts.values())
    background = max(counts.values()) if counts else 0
    return len(counts), (total - background) / total if total else 0.0
