"""A page as a real browser renders it: Debian's headless chromium (installed by .ci/install-deps.sh) opens
a copy of the page with a probe script added, and reports every image (loaded, its size, whether it is
blank: a flat image), every figure caption, and every resource the page requested (a page that works
offline requests none: its images are data)."""
import html
import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

PROBE = """<script>
window.addEventListener('load', () => {
  const images = [...document.images].map(img => {
    let flat = null;
    try {
      const c = document.createElement('canvas');
      c.width = img.naturalWidth; c.height = img.naturalHeight;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data;
      let lo = 765, hi = 0;
      for (let k = 0; k < d.length; k += 4 * 7) { const v = d[k] + d[k + 1] + d[k + 2]; lo = Math.min(lo, v); hi = Math.max(hi, v); }
      flat = hi - lo < 30;
    } catch (e) { flat = 'unreadable: ' + e; }
    return {source: img.src.slice(0, 22), complete: img.complete, width: img.naturalWidth, height: img.naturalHeight,
            flat: flat, alt: img.alt};
  });
  const requests = performance.getEntriesByType('resource').map(e => e.name);
  const captions = [...document.querySelectorAll('figcaption')].map(f => f.textContent.replace(/\s+/g, ' ').trim());
  const out = document.createElement('pre');
  out.id = 'silo-probe';
  out.textContent = JSON.stringify({images, requests, captions, title: document.title});
  document.body.appendChild(out);
});
</script>"""


def chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        raise RuntimeError("chromium is not installed: bash .ci/install-deps.sh")
    return exe


def render(page: Path) -> dict:
    """What chromium shows of `page` (an HTML file): {images, requests, captions, title}; a caption's
    whitespace collapsed to single spaces (pandoc wraps its lines)."""
    with tempfile.TemporaryDirectory(prefix="silo-browser-") as tmp:
        probe = Path(tmp) / "page.html"      # a folder of its own: nothing beside it to load by accident
        text = page.read_text()
        probe.write_text(text.replace("</body>", PROBE + "</body>") if "</body>" in text else text + PROBE)
        # On a loaded machine chromium may dump the page before its load event: try again (a page that
        # never loads fails all three)
        for attempt in range(3):
            r = subprocess.run([chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                                "--host-resolver-rules=MAP * ~NOTFOUND", f"--user-data-dir={tmp}/profile{attempt}",
                                "--virtual-time-budget=30000", "--dump-dom", probe.as_uri()],
                               capture_output=True, text=True, timeout=300)
            m = re.search(r'<pre id="silo-probe">(.*?)</pre>', r.stdout, re.S)
            if m:
                return json.loads(html.unescape(m.group(1)))
    raise RuntimeError(f"chromium gave no probe result (exit {r.returncode}): {r.stderr[-2000:]}")
