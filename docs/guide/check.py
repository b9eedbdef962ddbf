#!/usr/bin/env python3
"""The built user guide in a real browser.

Serves the book (`mdbook build docs/guide` writes docs/guide/book) on localhost, checks every page's
links (each internal link names a file of the book, and an anchor one of its ids), then loads every
page in headless Chromium and waits for each image to decode; fails on a broken link or an image
that does not load, and keeps a screenshot of the first page.

    python3 docs/guide/check.py [BOOK_DIR] [SCREENSHOT_PNG]

Debian's `chromium` (CHROMIUM names another binary). External links are listed, not fetched: CI
has no internet.
"""

import functools
import html.parser
import http.server
import json
import os
import shutil
import subprocess
import sys
import threading
import urllib.parse

HARNESS = "__browser_check.html"


class Page(html.parser.HTMLParser):
    """A page's ids, links and images."""

    def __init__(self):
        super().__init__()
        self.ids, self.links, self.images = set(), [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "a" and a.get("href"):
            self.links.append(a["href"])
        if tag == "img" and a.get("src"):
            self.images.append(a["src"])


def pages_of(book):
    out = {}
    for root, _, files in os.walk(book):
        for name in files:
            if name.endswith(".html") and name != HARNESS:
                path = os.path.join(root, name)
                page = Page()
                with open(path, encoding="utf-8") as f:
                    page.feed(f.read())
                out[os.path.relpath(path, book)] = page
    return out


def broken_links(book, pages):
    """Internal links to no file of the book, or to an id their page lacks; and the external ones."""
    broken, external = [], set()
    for rel, page in sorted(pages.items()):
        for href in page.links + page.images:
            url = urllib.parse.urlsplit(href)
            if url.scheme in ("http", "https", "mailto"):
                external.add(href)
                continue
            target = rel if not url.path else os.path.normpath(os.path.join(os.path.dirname(rel), urllib.parse.unquote(url.path)))
            path = os.path.join(book, target)
            if os.path.isdir(path):
                target, path = os.path.join(target, "index.html"), os.path.join(path, "index.html")
            if not os.path.isfile(path):
                broken.append(f"{rel}: {href} names no file of the book")
            elif url.fragment and target in pages and url.fragment not in pages[target].ids:
                broken.append(f"{rel}: {href} names no id of {target}")
    return broken, sorted(external)


def harness(pages):
    """A page that loads each page in a frame and decodes each of its images, then writes what failed."""
    return """<!doctype html><meta charset="utf-8"><body><script>
const pages = %s;
const report = (result) => fetch("/__result", {method: "POST", body: JSON.stringify(result)});
// An image decodes, fails, or is given up on after 20 s.
const decoded = (img) => Promise.race([img.decode().then(() => true, () => false), new Promise((done) => setTimeout(() => done(false), 20000))]);
async function check() {
  const failed = [];
  let images = 0;
  for (const page of pages) {
    const frame = document.createElement("iframe");
    // Tall enough that no image is left lazily unloaded below the fold.
    frame.style.width = "1280px";
    frame.style.height = "30000px";
    document.body.appendChild(frame);
    await new Promise((done) => { frame.onload = done; frame.src = page; });
    const doc = frame.contentDocument;
    if (!doc || !doc.body) { failed.push(page + ": did not load"); continue; }
    for (const img of doc.images) {
      images += 1;
      if (!(await decoded(img))) failed.push(page + ": image " + img.getAttribute("src") + " does not load");
    }
    frame.remove();
  }
  await report({pages: pages.length, images, failed});
}
check().catch((e) => report({pages: 0, images: 0, failed: ["the harness failed: " + e]}));
</script>""" % json.dumps(pages)


class BookHandler(http.server.SimpleHTTPRequestHandler):
    """Serves the book quietly, and takes the harness's result as a POST to /__result."""

    def log_message(self, *args):
        pass

    def do_POST(self):
        body = self.rfile.read(int(self.headers.get("Content-Length", 0)))
        self.send_response(204)
        self.end_headers()
        if self.path == "/__result":
            self.server.result = json.loads(body)
            self.server.done.set()


def serve(book):
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(BookHandler, directory=book))
    server.result, server.done = None, threading.Event()
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def chromium_command(*args):
    binary = os.environ.get("CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
    if not binary:
        sys.exit("no Chromium: apt-get install chromium (or set CHROMIUM)")
    return [binary, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run", *args]


def browse(server, url, seconds=240):
    """Chromium on the harness until it posts its result, exits, or `seconds` pass (a debugging port
    keeps a headless browser open after the page loads)."""
    with subprocess.Popen(chromium_command("--remote-debugging-port=0", url), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) as browser:
        for _ in range(seconds * 10):
            if server.done.wait(0.1) or browser.poll() is not None:
                break
        browser.terminate()
        _, err = browser.communicate(timeout=30)
    if server.result is None:
        sys.exit(f"Chromium posted no result in {seconds} s (exit {browser.returncode}): {err.strip()[-600:]}")
    return server.result


def main():
    book = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "docs/guide/book")
    shot = os.path.abspath(sys.argv[2] if len(sys.argv) > 2 else "target/guide-first-page.png")
    if not os.path.isfile(os.path.join(book, "index.html")):
        sys.exit(f"{book} holds no built book: run `mdbook build docs/guide` first")
    pages = pages_of(book)
    broken, external = broken_links(book, pages)
    # print.html repeats every page; the browser loads the pages themselves.
    loaded = sorted(p for p in pages if p not in ("print.html", "404.html"))
    with open(os.path.join(book, HARNESS), "w", encoding="utf-8") as f:
        f.write(harness(loaded))
    server = serve(book)
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    try:
        seen = browse(server, base + HARNESS)
        os.makedirs(os.path.dirname(shot), exist_ok=True)
        subprocess.run(chromium_command("--window-size=1280,900", f"--screenshot={shot}", base + "index.html"), capture_output=True, timeout=300)
    finally:
        server.shutdown()
        os.remove(os.path.join(book, HARNESS))
    failed = broken + seen["failed"]
    print(f"{len(pages)} pages, {sum(len(p.links) for p in pages.values())} links ({len(external)} external, not fetched), "
          f"{seen['images']} images loaded in Chromium over {seen['pages']} pages; screenshot {shot}"
          + ("" if os.path.isfile(shot) else " (not written)"))
    for line in failed:
        print("FAIL", line)
    if failed or seen["pages"] != len(loaded) or not os.path.isfile(shot):
        sys.exit(1)


if __name__ == "__main__":
    main()
