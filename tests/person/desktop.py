"""A throw-away desktop for one person-driven test: Xvfb, a D-Bus session bus, the AT-SPI bus
(at-spi-bus-launcher + at-spi2-registryd, activated through the session bus) and a temporary
HOME/XDG tree. Every process started here (and everything they start) carries the environment
marker NS_PERSON_RUN=<id>; stop() ends them by process group and then by that marker, so a run
leaves nothing behind even when a daemon forked away from its group."""

import os
import select
import shutil
import signal
import subprocess
import tempfile
import time
import uuid


class DesktopError(RuntimeError):
    pass


def _read_line(fd, timeout, what):
    """Reads one line from a pipe within `timeout` seconds (Xvfb -displayfd, dbus --print-address)."""
    deadline = time.monotonic() + timeout
    data = b""
    while not data.endswith(b"\n"):
        left = deadline - time.monotonic()
        if left <= 0:
            raise DesktopError(f"{what} did not start within {timeout:.0f} s (read so far: {data!r})")
        ready, _, _ = select.select([fd], [], [], left)
        if ready:
            chunk = os.read(fd, 256)
            if not chunk:
                raise DesktopError(f"{what} exited before it was ready (read so far: {data!r})")
            data += chunk
    return data.decode().strip()


class Desktop:
    def __init__(self, width, height, keep_dir=None):
        self.width, self.height = width, height
        self.run_id = uuid.uuid4().hex[:12]
        self.root = tempfile.mkdtemp(prefix="ns-person-")
        self.keep_dir = keep_dir
        self.procs = []  # (name, Popen)
        self.env = None

    # -- start -------------------------------------------------------------------------------
    def start(self):
        home = os.path.join(self.root, "home")
        runtime = os.path.join(self.root, "run")
        for d in (home, runtime, os.path.join(home, ".config"), os.path.join(home, ".local/share"),
                  os.path.join(home, ".cache")):
            os.makedirs(d, mode=0o700, exist_ok=True)
        env = {k: v for k, v in os.environ.items()
               if k in ("PATH", "LANG", "LC_ALL", "TZ", "LD_LIBRARY_PATH", "LD_PRELOAD",
                        "ASAN_OPTIONS", "LSAN_OPTIONS", "UBSAN_OPTIONS", "TSAN_OPTIONS")}
        env.update(HOME=home, XDG_RUNTIME_DIR=runtime, XDG_CONFIG_HOME=os.path.join(home, ".config"),
                   XDG_DATA_HOME=os.path.join(home, ".local/share"),
                   XDG_CACHE_HOME=os.path.join(home, ".cache"), NS_PERSON_RUN=self.run_id,
                   LC_NUMERIC="C")
        env.setdefault("LANG", "C.UTF-8")
        self.env = env
        self._start_x()
        self._start_dbus()
        return self

    def _spawn(self, name, argv, **kw):
        log = open(os.path.join(self.root, f"{name}.log"), "wb")
        p = subprocess.Popen(argv, env=self.env, stdin=subprocess.DEVNULL, stdout=kw.pop("stdout", log),
                             stderr=log, start_new_session=True, **kw)
        self.procs.append((name, p))
        return p

    def _start_x(self):
        r, w = os.pipe()
        self._spawn("xvfb", ["Xvfb", "-displayfd", str(w), "-screen", "0", f"{self.width}x{self.height}x24",
                             "-nolisten", "tcp", "-noreset", "+extension", "GLX"], pass_fds=(w,))
        os.close(w)
        try:
            num = _read_line(r, 20, "Xvfb")
        finally:
            os.close(r)
        self.env["DISPLAY"] = f":{num}"

    def _start_dbus(self):
        r, w = os.pipe()
        self._spawn("dbus", ["dbus-daemon", "--session", "--nofork", "--nopidfile", f"--print-address={w}"],
                    pass_fds=(w,))
        os.close(w)
        try:
            self.env["DBUS_SESSION_BUS_ADDRESS"] = _read_line(r, 20, "dbus-daemon --session")
        finally:
            os.close(r)
        # The AT-SPI bus: at-spi-bus-launcher owns org.a11y.Bus on the session bus, starts the
        # accessibility bus (its own dbus-daemon) and publishes its address on the X root window
        # (AT_SPI_BUS); at-spi2-registryd is activated on that bus when the first client asks.
        self._spawn("atspi-bus", ["/usr/libexec/at-spi-bus-launcher", "--launch-immediately"])
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            out = subprocess.run(["dbus-send", "--session", "--print-reply", "--dest=org.a11y.Bus", "/org/a11y/bus",
                                  "org.a11y.Bus.GetAddress"], env=self.env, capture_output=True, text=True)
            if out.returncode == 0 and "unix:" in out.stdout:
                return
            time.sleep(0.1)
        raise DesktopError("at-spi-bus-launcher did not answer org.a11y.Bus.GetAddress within 20 s "
                           f"(log {self.root}/atspi-bus.log)")

    def export_env(self):
        """Points this (the test) process at the desktop before pyatspi is imported."""
        for k in ("DISPLAY", "DBUS_SESSION_BUS_ADDRESS", "XDG_RUNTIME_DIR"):
            os.environ[k] = self.env[k]
        os.environ.pop("AT_SPI_BUS_ADDRESS", None)

    def app_env(self):
        env = dict(self.env)
        env.update(QT_LINUX_ACCESSIBILITY_ALWAYS_ON="1", QT_QPA_PLATFORM="xcb", QT_ACCESSIBILITY="1")
        return env

    def spawn_app(self, name, argv):
        log = open(os.path.join(self.root, f"{name}.log"), "wb")
        p = subprocess.Popen(argv, env=self.app_env(), stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                             start_new_session=True, cwd=self.root)
        self.procs.append((name, p))
        return p

    def log_of(self, name):
        try:
            with open(os.path.join(self.root, f"{name}.log"), "rb") as f:
                return f.read().decode(errors="replace")
        except OSError:
            return ""

    # -- screen ------------------------------------------------------------------------------
    def screenshot(self, path):
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        subprocess.run(["import", "-display", self.env["DISPLAY"], "-window", "root", path], env=self.env,
                       check=True, timeout=30, capture_output=True)

    def xdotool(self, *args):
        r = subprocess.run(["xdotool", *args], env=self.env, capture_output=True, text=True, timeout=20)
        if r.returncode != 0:
            raise DesktopError(f"xdotool {' '.join(args)} failed: {r.stderr.strip()}")
        return r.stdout.strip()

    # -- stop --------------------------------------------------------------------------------
    def _marked_pids(self):
        marker = f"NS_PERSON_RUN={self.run_id}".encode()
        pids = []
        for d in os.listdir("/proc"):
            if not d.isdigit() or int(d) == os.getpid():
                continue
            try:
                with open(f"/proc/{d}/environ", "rb") as f:
                    if marker in f.read().split(b"\0"):
                        pids.append(int(d))
            except OSError:
                pass
        return pids

    def stop(self):
        # The console first (it may still be writing), then the daemons, newest first.
        for name, p in reversed(self.procs):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
                try:
                    p.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    try:
                        os.killpg(p.pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
                    p.wait(timeout=5)
        for pid in self._marked_pids():
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + 5
        while self._marked_pids() and time.monotonic() < deadline:
            time.sleep(0.1)
        left = self._marked_pids()
        if self.keep_dir:
            shutil.copytree(self.root, self.keep_dir, dirs_exist_ok=True,
                            ignore=shutil.ignore_patterns("run", "home"))
        shutil.rmtree(self.root, ignore_errors=True)
        if left:
            raise DesktopError(f"processes left after the run: {left}")
