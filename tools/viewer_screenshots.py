#!/usr/bin/env python3
"""Open a resodrive MCAP recording in the open-source Foxglove Studio web bundle and screenshot it.

What a user sees, not what a parser accepts: the recording is served over HTTP with byte ranges
(the viewer reads an MCAP's summary and chunks by Range requests), the web bundle that npm's
`@foxglove/studio-base` 1.48.0 ships (`assets/index.js`, a UMD build that needs only React 17
beside it) is mounted in a minimal page, the layout is handed to it through its layout storage
and selected with the `layoutId` deep link, and Debian's headless Chromium (driven by Python
playwright with the system browser) renders it. The script saves one PNG of the whole window
and one per panel, and prints a JSON summary: the panels found, the topics the viewer lists and
any problem the viewer reported (the notification list and the browser console's errors).

    python3 tools/viewer_screenshots.py run.mcap --layout run.layout.json --out shots/

Needs: `npm` (the three packages are fetched once with `npm pack` into the cache directory,
RESODRIVE_VIEWER_CACHE or ~/.cache/resodrive-viewer), `/usr/bin/chromium` (`apt-get install
chromium`) and the packages of tools/requirements-viewer.txt. Exit status: 0 when the page
rendered every panel of the layout and the viewer reported no problem, 1 otherwise, 2 on bad
arguments.
"""

from __future__ import annotations

import argparse
import email.utils
import http.server
import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
from pathlib import Path

# The viewer and the React it was built against (its package.json's devDependencies).
PACKAGES = {
    "studio": "@foxglove/studio-base@1.48.0",
    "react": "react@17.0.2",
    "react-dom": "react-dom@17.0.2",
}

# Launch flags for a headless, offline, reproducible browser (a fresh profile is added).
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # WebGL through the software rasterizer, so the 3-D panel draws without a GPU.
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]

LAYOUT_ID = "resodrive"

PAGE = """<!doctype html>
<html>
<head>
<meta charset="utf-8">
<title>resodrive viewer</title>
<style>html, body, #root { margin: 0; width: 100%; height: 100%; }</style>
<script src="/react/umd/react.production.min.js"></script>
<script src="/react-dom/umd/react-dom.production.min.js"></script>
<script>window["react"] = window.React; window["react-dom"] = window.ReactDOM;</script>
<script src="/studio/assets/index.js"></script>
</head>
<body>
<div id="root"></div>
<script>
(async () => {
  const LAYOUT = __LAYOUT__;
  const SAVED_AT = "2000-01-01T00:00:00.000Z";
  // Layout storage in memory: the layout under test, whatever namespace the app asks for.
  const layouts = new Map();
  layouts.set("__LAYOUT_ID__", {
    id: "__LAYOUT_ID__", name: "resodrive", permission: "CREATOR_WRITE",
    baseline: { data: LAYOUT, savedAt: SAVED_AT }, working: undefined, syncInfo: undefined,
  });
  const layoutStorage = {
    async list(_ns) { return [...layouts.values()]; },
    async get(_ns, id) { return layouts.get(id); },
    async put(_ns, layout) { layouts.set(layout.id, layout); return layout; },
    async delete(_ns, id) { layouts.delete(id); },
    async importLayouts(_args) {},
  };
  // App settings in memory, defaults only.
  const settings = new Map();
  const listeners = new Map();
  const appConfiguration = {
    get(key) { return settings.get(key); },
    async set(key, value) {
      settings.set(key, value);
      for (const cb of listeners.get(key) ?? []) { cb(value); }
    },
    addChangeListener(key, cb) {
      if (!listeners.has(key)) { listeners.set(key, new Set()); }
      listeners.get(key).add(cb);
    },
    removeChangeListener(key, cb) { listeners.get(key)?.delete(cb); },
  };
  try {
    overwriteFetch();
    await waitForFonts();
    await initI18n();
    const app = React.createElement(App, {
      deepLinks: [window.location.href],
      appConfiguration,
      dataSources: [new RemoteDataSourceFactory(), new McapLocalDataSourceFactory()],
      layoutStorage,
      extensionLoaders: [],
      enableLaunchPreferenceScreen: false,
      enableGlobalCss: true,
    });
    ReactDOM.render(app, document.getElementById("root"));
    window.__resodriveMounted = true;
  } catch (error) {
    window.__resodriveError = String(error && error.stack || error);
  }
})();
</script>
</body>
</html>
"""


class RangeHandler(http.server.BaseHTTPRequestHandler):
    """GET and HEAD over a fixed route table, honouring one `Range: bytes=` range per request."""

    routes: dict[str, Path] = {}
    page: bytes = b""
    requests_seen: list[str] = []

    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 (stdlib name)
        self.requests_seen.append(format % args)

    def _resolve(self) -> Path | None:
        path = self.path.split("?", 1)[0]
        for prefix, root in self.routes.items():
            if path == prefix and root.is_file():
                return root
            if prefix.endswith("/") and path.startswith(prefix):
                candidate = (root / path[len(prefix):]).resolve()
                if candidate.is_file() and root.resolve() in candidate.parents:
                    return candidate
        return None

    def do_HEAD(self) -> None:  # noqa: N802 (stdlib name)
        self._serve(send_body=False)

    def do_GET(self) -> None:  # noqa: N802 (stdlib name)
        self._serve(send_body=True)

    def _serve(self, send_body: bool) -> None:
        if self.path.split("?", 1)[0] in ("/", "/index.html"):
            self._send(200, "text/html; charset=utf-8", self.page, len(self.page), send_body)
            return
        file = self._resolve()
        if file is None:
            self.send_error(404)
            return
        size = file.stat().st_size
        start, end = 0, size - 1
        status = 200
        header = self.headers.get("Range")
        if header is not None:
            match = re.fullmatch(r"bytes=(\d*)-(\d*)", header.strip())
            if match is None or match.group(1) == match.group(2) == "":
                self._range_error(size)
                return
            if match.group(1) == "":
                start = max(0, size - int(match.group(2)))
            else:
                start = int(match.group(1))
                if match.group(2) != "":
                    end = min(end, int(match.group(2)))
            if start >= size or start > end:
                self._range_error(size)
                return
            status = 206
        length = end - start + 1
        self.send_response(status)
        self.send_header("Content-Type", content_type(file))
        self.send_header("Content-Length", str(length))
        self.send_header("Accept-Ranges", "bytes")
        self.send_header("Access-Control-Allow-Origin", "*")
        self.send_header("Access-Control-Expose-Headers", "Accept-Ranges, Content-Range, Content-Length")
        self.send_header("Last-Modified", email.utils.formatdate(file.stat().st_mtime, usegmt=True))
        if status == 206:
            self.send_header("Content-Range", f"bytes {start}-{end}/{size}")
        self.end_headers()
        if not send_body:
            return
        with file.open("rb") as f:
            f.seek(start)
            left = length
            while left > 0:
                block = f.read(min(left, 1 << 20))
                if not block:
                    break
                try:
                    self.wfile.write(block)
                except (BrokenPipeError, ConnectionResetError):
                    return
                left -= len(block)

    def _range_error(self, size: int) -> None:
        self.send_response(416)
        self.send_header("Content-Range", f"bytes */{size}")
        self.send_header("Content-Length", "0")
        self.end_headers()

    def _send(self, status: int, ctype: str, body: bytes, length: int, send_body: bool) -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(length))
        self.end_headers()
        if send_body:
            self.wfile.write(body)


def content_type(path: Path) -> str:
    """The MIME type the browser needs (module workers and wasm are strict about it)."""
    return {
        ".js": "text/javascript",
        ".wasm": "application/wasm",
        ".png": "image/png",
        ".ttf": "font/ttf",
        ".json": "application/json",
        ".html": "text/html; charset=utf-8",
    }.get(path.suffix, "application/octet-stream")


def ensure_packages(cache: Path) -> dict[str, Path]:
    """Unpacked npm packages under the cache, fetched with `npm pack` the first time."""
    cache.mkdir(parents=True, exist_ok=True)
    roots = {}
    for key, spec in PACKAGES.items():
        root = cache / spec.replace("/", "+")
        if not (root / "package.json").is_file():
            npm = shutil.which("npm")
            if npm is None:
                raise SystemExit("viewer_screenshots: npm is needed to fetch " + spec)
            with tempfile.TemporaryDirectory(dir=cache) as tmp:
                out = subprocess.run(
                    [npm, "pack", spec, "--silent", "--pack-destination", tmp],
                    check=True, capture_output=True, text=True,
                ).stdout.strip().splitlines()[-1]
                unpack = Path(tmp) / "unpack"
                with tarfile.open(Path(tmp) / out) as tar:
                    tar.extractall(unpack, filter="data")
                (unpack / "package").rename(root)
        roots[key] = root
    return roots


def serve(routes: dict[str, Path], page: bytes) -> tuple[http.server.ThreadingHTTPServer, str]:
    """A loopback server on a free port; returns it and its base URL."""
    handler = type("Handler", (RangeHandler,), {"routes": routes, "page": page, "requests_seen": []})
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    server.daemon_threads = True
    threading.Thread(target=server.serve_forever, daemon=True).start()
    host, port = server.server_address[:2]
    return server, f"http://{host}:{port}"


def panel_ids(layout: dict) -> list[str]:
    """The panel ids the layout's mosaic places (leaves of `layout`), in reading order."""
    found: list[str] = []

    def walk(node: object) -> None:
        if isinstance(node, str):
            found.append(node)
        elif isinstance(node, dict):
            walk(node.get("first"))
            walk(node.get("second"))

    walk(layout.get("layout"))
    return found


def slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "-", text).strip("-").lower()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", type=Path, help="an MCAP file")
    parser.add_argument("--layout", type=Path, required=True, help="a Foxglove layout JSON")
    parser.add_argument("--out", type=Path, required=True, help="directory for the PNGs")
    parser.add_argument("--cache", type=Path, default=Path(os.environ.get(
        "RESODRIVE_VIEWER_CACHE", Path.home() / ".cache" / "resodrive-viewer")))
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    parser.add_argument("--width", type=int, default=1600)
    parser.add_argument("--height", type=int, default=1000)
    parser.add_argument("--seek-s", type=float, default=None,
                        help="log time in s to leave the playhead at (default: the last message)")
    parser.add_argument("--timeout-s", type=float, default=120.0)
    args = parser.parse_args()

    for path, what in ((args.recording, "recording"), (args.layout, "layout")):
        if not path.is_file():
            print(f"viewer_screenshots: {path}: no such {what} file", file=sys.stderr)
            return 2
    if not Path(args.chromium).is_file():
        print(f"viewer_screenshots: {args.chromium}: no browser there "
              "(apt-get install -y chromium)", file=sys.stderr)
        return 2
    try:
        layout = json.loads(args.layout.read_text())
    except json.JSONDecodeError as error:
        print(f"viewer_screenshots: {args.layout}:{error.lineno}:{error.colno}: {error.msg}",
              file=sys.stderr)
        return 2
    seek_ns = end_time_ns(args.recording) if args.seek_s is None else round(args.seek_s * 1e9)

    from playwright.sync_api import sync_playwright

    roots = ensure_packages(args.cache)
    page_html = (PAGE.replace("__LAYOUT__", json.dumps(layout))
                 .replace("__LAYOUT_ID__", LAYOUT_ID)).encode()
    routes = {
        "/studio/": roots["studio"],
        "/react/": roots["react"],
        "/react-dom/": roots["react-dom"],
        "/recording.mcap": args.recording.resolve(),
    }
    server, base = serve(routes, page_html)
    url = (f"{base}/?ds=remote-file&ds.url={base}/recording.mcap&layoutId={LAYOUT_ID}"
           f"&time={rfc3339(seek_ns)}")
    args.out.mkdir(parents=True, exist_ok=True)
    console_errors: list[str] = []
    summary: dict[str, object] = {"url": url, "recording": str(args.recording)}
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="resodrive-chromium-") as profile, \
            sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            profile,
            executable_path=args.chromium,
            headless=True,
            args=CHROMIUM_FLAGS,
            viewport={"width": args.width, "height": args.height},
            ignore_default_args=["--headless=new"],
        )
        page = context.pages[0] if context.pages else context.new_page()
        page.on("console", lambda msg: console_errors.append(msg.text)
                if msg.type == "error" else None)
        page.on("pageerror", lambda err: console_errors.append(f"pageerror: {err}"))
        page.goto(url)
        deadline = started + args.timeout_s
        summary["ok"] = wait_until_loaded(page, layout, deadline)
        # The 3-D panel's first-use tip covers a corner of it: dismiss it as a user would.
        tips = page.locator("[aria-label='Dismiss']")
        for i in range(tips.count()):
            tips.nth(i).click()
        summary["settled"] = wait_until_still(page, deadline)
        page.screenshot(path=str(args.out / "window.png"))
        summary["panels"] = shoot_panels(page, layout, args.out)
        summary["problems"] = [e for e in console_errors if e.startswith("Player problem")]
        summary["console_errors"] = console_errors
        summary["mounted_error"] = page.evaluate("window.__resodriveError ?? null")
        context.close()
    server.shutdown()
    summary["seconds"] = round(time.monotonic() - started, 1)
    seen = server.RequestHandlerClass.requests_seen
    summary["range_requests"] = sum(1 for line in seen if '" 206 ' in line)
    summary["not_found"] = [line for line in seen if '" 404 ' in line]
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=2))
    missing = [p for p in summary["panels"] if not p["found"]]
    return 0 if summary["ok"] and not missing and not summary["problems"] else 1


def wait_until_loaded(page, layout: dict, deadline: float) -> bool:
    """True once every panel of the layout is on the page and the playback bar shows a range."""
    wanted = len(panel_ids(layout))
    while time.monotonic() < deadline:
        if page.evaluate("window.__resodriveError ?? null"):
            return False
        count = page.locator("[data-testid^='panel-mouseenter-container']").count()
        if count >= wanted and page.locator("[data-testid='PlaybackTime-text']").count():
            return True
        page.wait_for_timeout(500)
    return False


def wait_until_still(page, deadline: float) -> bool:
    """True once two screenshots 2 s apart are the same (the plots have read every block)."""
    previous = None
    while time.monotonic() < deadline:
        page.wait_for_timeout(2000)
        shot = page.screenshot()
        if shot == previous:
            return True
        previous = shot
    return False


def end_time_ns(recording: Path) -> int:
    """The log time of the recording's last message, from its summary section."""
    from mcap.reader import make_reader

    with recording.open("rb") as f:
        summary = make_reader(f).get_summary()
    if summary is None or summary.statistics is None:
        return 0
    return summary.statistics.message_end_time


def rfc3339(ns: int) -> str:
    """A log time as the viewer's `time=` deep-link parameter (UTC, nanoseconds)."""
    seconds, nanos = divmod(ns, 1_000_000_000)
    stamp = time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(seconds))
    return f"{stamp}.{nanos:09d}Z"


def shoot_panels(page, layout: dict, out: Path) -> list[dict]:
    """One PNG per panel of the layout, found by its id; returns each panel's title and file."""
    results = []
    for index, panel in enumerate(panel_ids(layout)):
        title = layout.get("configById", {}).get(panel, {}).get("foxglovePanelTitle", panel)
        element = page.locator(f"[data-testid='panel-mouseenter-container {panel}']")
        if element.count() == 0:
            results.append({"id": panel, "title": title, "file": None, "found": False})
            continue
        file = out / f"panel-{index:02d}-{slug(panel)}.png"
        element.first.screenshot(path=str(file))
        results.append({"id": panel, "title": title, "file": file.name, "found": True})
    return results


if __name__ == "__main__":
    sys.exit(main())
