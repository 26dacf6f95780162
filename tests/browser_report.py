#!/usr/bin/env python3
"""The report of a small real run in a real browser: Debian's chromium, headless, driven over the DevTools
protocol (python3-websockets). Fails on any console error or uncaught exception, any resource that failed
to load, any <img> with naturalWidth 0, a <video> whose duration is not the MP4's (ffprobe), or a link to
a file that does not exist or an anchor that is not on the page, or, printed on A4, a figure larger than a
page or free to split. Keeps a screenshot (report.png, and a small report_small.png) and Chromium's PDF
of the printed page (report.pdf) in the scratch folder.

Usage: browser_report.py <millviz> <scratch folder> <millviz_report_fixture>   (makes the outputs, then checks)
       browser_report.py --check <outputs folder> <scratch>     (checks the report of existing outputs)
"""
import asyncio
import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.parse

try:
    import websockets
except ImportError as e:
    print("FAIL: cannot import websockets (%s); install python3-websockets (scripts/install-deps.sh), run with /usr/bin/python3" % e)
    sys.exit(1)

errors = []


def fail(msg):
    errors.append(msg)
    print("FAIL: " + msg)


def run(cmd, env=None):
    print("+ " + " ".join(cmd))
    r = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(r.stdout.rstrip())
    return r.returncode


def make_outputs(binary, out, tmp, fixture):
    """A small real run01 with its video, Figures 2-6 drawn from that one run (the fixture program stands it
    in for every run the recipes name), and a two-seed ensemble of a small scene: partial outputs (no
    Table 1, no figures over seeds), so the page also has to say what is missing."""
    env = dict(os.environ, MILLVIZ_CACHE_DIR=os.path.join(tmp, "cache"))
    scene = os.path.join(tmp, "run01.toml")  # named run01 so that it is the report's run 1
    with open(scene, "w") as f:
        # design reading: this small scene ignites and spreads within its 0.1 s only there
        f.write('base = "run01"\n[charge]\nparticle_count = 1000\n[contacts]\nreading = "design"\n'
                "[reaction]\nrelaxation_periods = 0.5\nrate_constant_per_s = 2000\nalpha_min = 0.05\nmax_time_s = 0.1\n[output]\n"
                "snapshot_times_s = [0.0, 0.1]\nhistogram_times_s = [0.05, 0.06, 0.07]\n[render]\nwidth_px = 320\n"
                "height_px = 180\n[video]\nframe_interval_s = 0.002\n")
    if run([binary, "run", scene, "--out", os.path.join(out, "run01"), "--video", "--no-progress"], env) != 0:
        fail("millviz run (the small run01 with --video) failed")
    if run([fixture, scene, os.path.join(out, "run01"), os.path.join(out, "figures")], env) != 0:
        fail("the figures fixture failed")
    small = os.path.join(tmp, "small.toml")
    with open(small, "w") as f:
        f.write('base = "run01"\n[charge]\nparticle_count = 300\n[reaction]\nmax_time_s = 0.2\n[output]\n'
                "snapshot_times_s = []\nhistogram_times_s = []\n")
    if run([binary, "ensemble", small, "--seeds", "2", "--out", os.path.join(out, "ensemble"), "--no-progress"], env) != 0:
        fail("millviz ensemble (two seeds of a small scene) failed")


def ffprobe_duration(path):
    r = subprocess.run(["ffprobe", "-v", "error", "-show_entries", "format=duration", "-of", "json", path],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        return float(json.loads(r.stdout)["format"]["duration"])
    except (ValueError, KeyError):
        fail("ffprobe cannot read %s: %s" % (path, r.stdout.strip()[-300:]))
        return None


class Cdp:
    def __init__(self, ws):
        self.ws, self.next_id, self.pending, self.events = ws, 0, {}, []

    async def reader(self):
        async for raw in self.ws:
            msg = json.loads(raw)
            if "id" in msg and msg["id"] in self.pending:
                self.pending.pop(msg["id"]).set_result(msg)
            else:
                self.events.append(msg)

    async def call(self, method, session=None, **params):
        self.next_id += 1
        fut = asyncio.get_running_loop().create_future()
        self.pending[self.next_id] = fut
        msg = {"id": self.next_id, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        await self.ws.send(json.dumps(msg))
        r = await asyncio.wait_for(fut, 60)
        if "error" in r:
            raise RuntimeError("%s: %s" % (method, r["error"]))
        return r.get("result", {})


PAGE_STATE = """(async () => {
  const v = document.querySelector('video');
  if (v && !(v.readyState >= 1)) {
    await new Promise(res => { v.addEventListener('loadedmetadata', res); v.addEventListener('error', res);
                               setTimeout(res, 20000); });
  }
  await Promise.all([...document.images].map(i => i.complete ? null : new Promise(r => { i.onload = i.onerror = r; })));
  let posterWidth = null;  // the poster frame, loaded as an image
  if (v && v.getAttribute('poster')) {
    posterWidth = await new Promise(r => { const im = new Image(); im.onload = () => r(im.naturalWidth);
                                           im.onerror = () => r(0); im.src = v.poster; });
  }
  return JSON.stringify({
    images: [...document.images].map(i => ({src: i.getAttribute('src'), w: i.naturalWidth, h: i.naturalHeight})),
    video: v ? {src: v.currentSrc, duration: v.duration, error: v.error ? v.error.code : null, w: v.videoWidth,
                poster: v.getAttribute('poster'), posterWidth: posterWidth} : null,
    links: [...document.querySelectorAll('a[href]')].map(a => a.getAttribute('href')),
    sources: [...document.querySelectorAll('[src]')].map(e => e.getAttribute('src')),
    ids: [...document.querySelectorAll('[id]')].map(e => e.id),
    missing: [...document.querySelectorAll('.missing')].map(e => e.textContent),
    external: [...document.querySelectorAll('script,link[rel=stylesheet],iframe')].length,
    height: document.documentElement.scrollHeight
  });
})()"""


# A4's printable area at 12 mm margins in CSS pixels (96 per inch): 186 x 273 mm.
PRINT_W, PRINT_H = 703, 1031
PRINT_STATE = """JSON.stringify([...document.querySelectorAll('figure')].map(f => {
  const b = f.getBoundingClientRect(), i = f.querySelector('img');
  return {id: f.id || (i ? i.getAttribute('src') : ''), w: b.width, h: b.height, scroll: document.documentElement.scrollWidth,
          breakInside: getComputedStyle(f).breakInside};
}))"""


async def browse(index, shot):
    prof = tempfile.mkdtemp(prefix="millviz-chromium-")
    cmd = ["chromium", "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run", "--no-default-browser-check",
           "--disable-extensions", "--disable-background-networking", "--mute-audio", "--remote-debugging-port=0",
           "--user-data-dir=" + prof, "about:blank"]
    # its log goes to a file, not a pipe nobody reads while it runs (a full pipe would stop chromium)
    err = tempfile.TemporaryFile()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
    try:
        port_file = os.path.join(prof, "DevToolsActivePort")
        for _ in range(300):
            if os.path.exists(port_file) and len(open(port_file).read().split()) >= 2:
                break
            if proc.poll() is not None:
                err.seek(0)
                raise RuntimeError("chromium exited: " + err.read().decode(errors="replace")[-2000:])
            time.sleep(0.1)
        else:
            err.seek(0)
            raise RuntimeError("chromium wrote no DevToolsActivePort in 30 s: " + err.read().decode(errors="replace")[-2000:])
        port, path = open(port_file).read().split()[:2]
        async with websockets.connect("ws://127.0.0.1:%s%s" % (port, path), max_size=2**27) as ws:
            cdp = Cdp(ws)
            reader = asyncio.create_task(cdp.reader())
            target = (await cdp.call("Target.createTarget", url="about:blank"))["targetId"]
            s = (await cdp.call("Target.attachToTarget", targetId=target, flatten=True))["sessionId"]
            for domain in ("Page", "Runtime", "Log", "Network"):
                await cdp.call(domain + ".enable", s)
            await cdp.call("Emulation.setDeviceMetricsOverride", s, width=1280, height=900, deviceScaleFactor=1, mobile=False)
            await cdp.call("Page.navigate", s, url="file://" + urllib.parse.quote(os.path.abspath(index)))
            for _ in range(300):  # the load event
                if any(e.get("method") == "Page.loadEventFired" for e in cdp.events):
                    break
                await asyncio.sleep(0.1)
            else:
                fail("the page did not finish loading in 30 s")
            r = await cdp.call("Runtime.evaluate", s, expression=PAGE_STATE, awaitPromise=True, returnByValue=True)
            state = json.loads(r["result"]["value"])
            await asyncio.sleep(0.5)  # late console messages
            height = min(int(state["height"]), 16000)
            shot_r = await cdp.call("Page.captureScreenshot", s, format="png", captureBeyondViewport=True,
                                    clip={"x": 0, "y": 0, "width": 1280, "height": height, "scale": 1})
            with open(shot, "wb") as f:
                f.write(base64.b64decode(shot_r["data"]))
            top = await cdp.call("Page.captureScreenshot", s, format="png")
            with open(shot.replace(".png", "_top.png"), "wb") as f:
                f.write(base64.b64decode(top["data"]))
            # printed on A4 (12 mm margins, the page's @page): every figure fits one page, and Chromium's PDF
            await cdp.call("Emulation.setEmulatedMedia", s, media="print")
            await cdp.call("Emulation.setDeviceMetricsOverride", s, width=PRINT_W, height=PRINT_H, deviceScaleFactor=1, mobile=False)
            r = await cdp.call("Runtime.evaluate", s, expression=PRINT_STATE, returnByValue=True)
            state["print"] = json.loads(r["result"]["value"])
            pdf = await cdp.call("Page.printToPDF", s, paperWidth=8.27, paperHeight=11.69, marginTop=0.47, marginBottom=0.47,
                                 marginLeft=0.47, marginRight=0.47, preferCSSPageSize=True)
            with open(shot.replace(".png", ".pdf"), "wb") as f:
                f.write(base64.b64decode(pdf["data"]))
            events = list(cdp.events)
            reader.cancel()
            return state, events
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        err.close()
        shutil.rmtree(prof, ignore_errors=True)


def check(out, tmp, expect_missing):
    index = os.path.join(out, "report", "index.html")
    html = open(index, encoding="utf-8").read()
    for bad in ("http://", "https://", "//cdn", "<script"):
        if bad in html:
            fail("index.html contains '%s': the page must be offline and script-free" % bad)
    shot = os.path.join(tmp, "report.png")
    state, events = asyncio.run(browse(index, shot))
    print("page: %d images, %d links, video %s, %d 'not made yet' notes, screenshot %s" % (
        len(state["images"]), len(state["links"]), state["video"], len(state["missing"]), shot))
    for e in events:
        m, p = e.get("method"), e.get("params", {})
        if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            fail("console %s: %s" % (p["type"], " ".join(str(a.get("value", a.get("description"))) for a in p.get("args", []))))
        elif m == "Runtime.exceptionThrown":
            fail("uncaught exception: %s" % p.get("exceptionDetails", {}).get("text"))
        elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            fail("console error: %s %s" % (p["entry"].get("text"), p["entry"].get("url", "")))
        elif m == "Network.loadingFailed" and not p.get("canceled"):
            fail("a resource failed to load: %s (%s)" % (p.get("errorText"), p.get("requestId")))
    if state["external"]:
        fail("the page has %d script, style sheet or iframe elements" % state["external"])
    for img in state["images"]:
        if img["w"] == 0:
            fail("image %s did not load (naturalWidth 0)" % img["src"])
    base = os.path.dirname(os.path.abspath(index))
    for href in state["links"] + state["sources"] + ([v["poster"]] if (v := state["video"]) and v["poster"] else []):
        if href.startswith("#"):
            if href[1:] not in state["ids"]:
                fail("link %s: no element with that id" % href)
            continue
        if href.startswith("data:"):
            continue
        u = urllib.parse.urlparse(href)
        if u.scheme or u.netloc:
            fail("link %s is not relative" % href)
            continue
        target = os.path.normpath(os.path.join(base, urllib.parse.unquote(u.path)))
        if not os.path.exists(target):
            fail("broken link %s (%s does not exist)" % (href, target))
    v = state["video"]
    mp4 = os.path.join(out, "run01", "run01.mp4")
    if expect_missing and not os.path.exists(mp4):  # the outputs made here include run01's video
        fail("%s missing: the run with --video wrote no video" % mp4)
    if expect_missing and v is None:
        fail("the page has no <video>")
    if os.path.exists(mp4):
        if v is None:
            fail("run01.mp4 exists but the page has no <video>")
        else:
            want = ffprobe_duration(mp4)
            if v["error"] is not None or not isinstance(v["duration"], (int, float)):
                fail("the video did not load in the browser (error %s, duration %s)" % (v["error"], v["duration"]))
            elif want is None:
                pass
            elif abs(v["duration"] - want) > 0.01:  # [s], a third of a frame at 30 frames/s
                fail("the browser's video duration %.3f s differs from ffprobe's %.3f s" % (v["duration"], want))
            else:
                print("video: %.3f s in the browser, %.3f s by ffprobe" % (v["duration"], want))
            if not v["poster"]:
                fail("the video has no poster frame")
            elif not v["posterWidth"]:
                fail("the poster frame %s did not load (naturalWidth 0)" % v["poster"])
    if expect_missing and len(state["images"]) < 9:
        fail("%d images on the page, expected Figures 2-6 and 3-6 over seeds" % len(state["images"]))
    if expect_missing and not state["missing"]:
        fail("partial outputs, yet the page says nothing is missing")
    for text in state["missing"]:
        if "millviz " not in text:
            fail("a missing item without the command that makes it: " + text)
    figs = state.get("print", [])
    if expect_missing and len(figs) < 5:
        fail("printed: %d figures, expected at least Figures 2-6" % len(figs))
    for f in figs:
        if f["h"] > PRINT_H or f["w"] > PRINT_W + 0.5:
            fail("printed on A4, figure %s is %.0f x %.0f px: larger than a page's %d x %d" % (f["id"], f["w"], f["h"], PRINT_W, PRINT_H))
        if f["breakInside"] != "avoid":
            fail("printed, figure %s may be split over pages (break-inside %s)" % (f["id"], f["breakInside"]))
    pdf = shot.replace(".png", ".pdf")
    info = subprocess.run(["pdfinfo", pdf], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True).stdout
    pages = [l.split()[-1] for l in info.splitlines() if l.startswith("Pages:")]
    if not pages or int(pages[0]) < 2:
        fail("Chromium's PDF of the report (%s) has no pages or one: %s" % (pdf, info.strip()[-200:]))
    else:
        print("printed: %s pages (%s), %d figures, each within a page" % (pages[0], pdf, len(figs)))
    # a smaller copy of the top of the page for README
    small = os.path.join(tmp, "report_small.png")
    subprocess.run(["ffmpeg", "-v", "error", "-y", "-i", shot.replace(".png", "_top.png"), "-vf", "scale=800:-1", small], check=False)


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--check":
        out, tmp = sys.argv[2], sys.argv[3]
        os.makedirs(tmp, exist_ok=True)
        check(out, tmp, expect_missing=False)
    else:
        binary, tmp, fixture = sys.argv[1], sys.argv[2], sys.argv[3]
        shutil.rmtree(tmp, ignore_errors=True)
        os.makedirs(tmp)
        out = os.path.join(tmp, "out")
        make_outputs(binary, out, tmp, fixture)
        # the figures' data against independent definitions (Eq. 2, Eq. 3, the CDF, the snapshot)
        if run([sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)), "check_figure_csvs.py"),
                os.path.join(out, "figures"), os.path.join(out, "run01")]) != 0:
            fail("the figures' CSV files do not match their definitions (check_figure_csvs.py)")
        if run([binary, "report", "--out", out]) != 0:
            fail("millviz report failed")
        elif not errors:
            check(out, tmp, expect_missing=True)
    if errors:
        print("%d failure(s)" % len(errors))
        sys.exit(1)
    print("OK")


if __name__ == "__main__":
    main()
