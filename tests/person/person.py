"""A person at the console, through the accessibility tree: find controls by accessible name,
read what they show, and act with real X input (xdotool) at their on-screen centres.
Import only after Desktop.export_env() (pyatspi connects to the desktop's AT-SPI bus)."""

import os
import re
import time

import pyatspi


class PersonError(AssertionError):
    pass


KEY_STEP_DEG = 0.5  # the virtual master's arrow-key step (ui/virtual_master_dock.hpp)
MAX_CHILDREN = 400  # tables and lists with more rows are not searched row by row


def _matches(have, want):
    """Exact accessible name, or the button text with its shortcut hint: "Engage (Space)"."""
    return have == want or have.startswith(want + " (")


class Person:
    def __init__(self, desktop, app_name, log, shots=None):
        self.desktop = desktop
        self.app_name = app_name
        self.app = None
        self.log = log
        self.shots = shots  # directory for a screenshot of every step, or None
        self.step_no = 0

    # -- the tree ----------------------------------------------------------------------------
    def wait_app(self, timeout=60, proc=None):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if proc is not None and proc.poll() is not None:
                raise PersonError(f"the console exited with {proc.returncode} before its window appeared")
            desk = pyatspi.Registry.getDesktop(0)
            for i in range(desk.childCount):
                a = desk.getChildAtIndex(i)
                if a is not None and a.name == self.app_name and a.childCount > 0:
                    self.app = a
                    return a
            time.sleep(0.2)
        raise PersonError(f"no application '{self.app_name}' on the AT-SPI desktop after {timeout} s")

    # Every AT-SPI call is a D-Bus round trip answered by the console's GUI thread between two
    # frames (0.02-0.15 s here), so the tree is walked once into an index of named nodes (the
    # objects stay valid while their widgets live) and only re-read where names change.
    SKIP_ROLES = ("table", "tree", "tree table", "menu bar", "scroll bar", "progress bar")
    SKIP_NAMES = ("Diagnostics", "Calibration", "Nodes", "Real-time loop and buses")

    def index(self):
        """One walk: every node as an entry {name, node, parent entry, role, extents cache}."""
        self.entries = []
        stack = [(self.app, None)]
        while stack:
            n, parent = stack.pop()
            try:
                name = n.name
                count = n.childCount
            except Exception:
                continue
            e = {"name": name, "node": n, "parent": parent, "role": None}
            self.entries.append(e)
            if count > MAX_CHILDREN or name in self.SKIP_NAMES:
                continue
            if count and self.role(e) in self.SKIP_ROLES:
                continue
            for i in reversed(range(count)):
                try:
                    stack.append((n.getChildAtIndex(i), e))
                except Exception:
                    pass
        self.by_node = {id(e["node"]): e for e in self.entries}
        self.indexed_at = time.monotonic()
        self.log(f"indexed {len(self.entries)} nodes")

    @staticmethod
    def role(e):
        if e["role"] is None:
            e["role"] = e["node"].getRoleName()
        return e["role"]

    def nodes(self, root=None):
        stack = [root or self.app]
        while stack:
            n = stack.pop()
            if n is None:
                continue
            yield n
            try:
                count = n.childCount
            except Exception:
                continue
            if count > MAX_CHILDREN:
                continue
            for i in reversed(range(count)):
                try:
                    stack.append(n.getChildAtIndex(i))
                except Exception:
                    pass

    def _lookup(self, name, role):
        out = []
        for e in self.entries:
            if e["name"] and _matches(e["name"], name):
                try:
                    if role is None or self.role(e) == role:
                        out.append(e["node"])
                except Exception:
                    pass
        return out

    def _refresh_names(self, role):
        """Re-reads the names of the indexed nodes of `role` (buttons change their text)."""
        for e in self.entries:
            try:
                if e["name"] and self.role(e) == role:
                    e["name"] = e["node"].name
            except Exception:
                pass

    def find_all(self, name, role=None):
        if not hasattr(self, "entries"):
            self.index()
        found = self._lookup(name, role)
        if not found and role == "push button":
            self._refresh_names(role)
            found = self._lookup(name, role)
        return found

    def find(self, name, role=None, timeout=10.0, showing=True):
        """The control named `name` (showing ones first), waiting up to `timeout` s for it."""
        deadline = time.monotonic() + timeout
        reindexed = False
        while True:
            found = self.find_all(name, role)
            shown = [n for n in found if self.is_showing(n)]
            if shown or (found and not showing):
                return (shown or found)[0]
            if time.monotonic() >= deadline:
                if not found and not reindexed and time.monotonic() - self.indexed_at > 30:
                    # a control created since the index was made (at most one walk in 30 s)
                    self.index()
                    reindexed = True
                    continue
                what = f"{role} '{name}'" if role else f"'{name}'"
                state = "not showing" if found else "not in the accessibility tree"
                raise PersonError(f"{what} is {state} (waited {timeout:.0f} s)")
            time.sleep(0.2)

    def exists(self, name, role=None):
        return bool(self.find_all(name, role))

    @staticmethod
    def states(n):
        return n.getState()

    def is_showing(self, n):
        try:
            s = n.getState()
            return s.contains(pyatspi.STATE_SHOWING) and s.contains(pyatspi.STATE_VISIBLE)
        except Exception:
            return False

    @staticmethod
    def is_enabled(n):
        s = n.getState()
        return s.contains(pyatspi.STATE_ENABLED) and s.contains(pyatspi.STATE_SENSITIVE)

    @staticmethod
    def extents(n):
        e = n.queryComponent().getExtents(pyatspi.DESKTOP_COORDS)
        return (e.x, e.y, e.width, e.height)

    @staticmethod
    def text_of(n):
        """What the control shows: its text (labels, spin boxes), else its name."""
        try:
            t = n.queryText()
            return t.getText(0, -1)
        except NotImplementedError:
            return n.name
        except Exception:
            return n.name

    def read(self, name, role=None, timeout=10.0):
        return self.text_of(self.find(name, role, timeout)).strip()

    def read_or_empty(self, name, role=None):
        found = self.find_all(name, role)
        shown = [n for n in found if self.is_showing(n)]
        return self.text_of(shown[0]).strip() if shown else ""

    def value_of(self, name):
        return self.find(name).queryValue().currentValue

    def window(self):
        return self.find("NeedleSteer console", "frame", timeout=5)

    def current_step(self):
        """The step list's current item (marked with a triangle), without its mark."""
        if not hasattr(self, "step_items"):
            lists = self.find_all("Procedure steps", "list") or [e["node"] for e in self.entries
                                                                 if e["role"] == "list"]
            if not lists:
                raise PersonError("no 'Procedure steps' list in the accessibility tree")
            self.step_items = [lists[0].getChildAtIndex(i) for i in range(lists[0].childCount)]
        for item in self.step_items:
            name = item.name
            if name.startswith("\u25B6"):
                return name[1:].strip()
        return ""

    # -- acting ------------------------------------------------------------------------------
    def visible_rect(self, n):
        """n's extents clipped by every ancestor's (a scroll area's viewport clips its content).
        Remembered per control (AT-SPI reads are slow); read afresh when a remembered clip says the
        control cannot be clicked (forget_layout)."""
        if not hasattr(self, "_visible"):
            self._visible = {}
        key = id(n)
        if key not in self._visible:
            self._visible[key] = self._visible_rect(n)
        return self._visible[key]

    def _extents_of(self, e):
        if "ext" not in e:
            e["ext"] = self.extents(e["node"])
        return e["ext"]

    def _visible_rect(self, n):
        x, y, w, h = self.extents(n)
        x1, y1, x2, y2 = x, y, x + w, y + h
        e = self.by_node.get(id(n))
        p = e["parent"] if e else None
        while p is not None and p["parent"] is not None:  # up to the window, not the application
            try:
                px, py, pw, ph = self._extents_of(p)
            except Exception:
                break
            if pw > 0 and ph > 0:
                x1, y1, x2, y2 = max(x1, px), max(y1, py), min(x2, px + pw), min(y2, py + ph)
            p = p["parent"]
        x1, y1 = max(x1, 0), max(y1, 0)
        x2, y2 = min(x2, self.desktop.width), min(y2, self.desktop.height)
        return x1, y1, x2, y2

    def forget_layout(self, n):
        """Drops the remembered extents of n and its ancestors: the Now panel grows with a notice
        and moves what is under it, so a remembered clip can be stale."""
        getattr(self, "_visible", {}).pop(id(n), None)
        e = self.by_node.get(id(n))
        p = e["parent"] if e else None
        while p is not None:
            p.pop("ext", None)
            p = p["parent"]

    def centre(self, n, what):
        x, y, w, h = self.extents(n)
        x1, y1, x2, y2 = self.visible_rect(n)
        cx, cy = x + w // 2, y + h // 2
        if not (x1 <= cx < x2 and y1 <= cy < y2):
            self.forget_layout(n)  # read the layout afresh before saying it is clipped
            x1, y1, x2, y2 = self.visible_rect(n)
        if not (x1 <= cx < x2 and y1 <= cy < y2):
            raise PersonError(f"{what} at {x},{y} {w}x{h} is not on screen where a person could click it "
                              f"(visible part: {x1},{y1}..{x2},{y2}; screen {self.desktop.width}x{self.desktop.height})")
        return cx, cy

    def click(self, name, role="push button", timeout=10.0):
        n = self.find(name, role, timeout)
        what = f"{role} '{name}'"
        if not self.is_enabled(n):
            raise PersonError(f"{what} is disabled: a person cannot use it here "
                              f"(robot state '{self.read_or_empty('Robot state')}', step '{self.current_step()}', "
                              f"instruction '{self.read_or_empty('Instruction')}')")
        cx, cy = self.centre(n, what)
        self.log(f"click {what} at ({cx}, {cy})")
        self.desktop.xdotool("mousemove", "--sync", str(cx), str(cy), "click", "1")
        return n

    def key(self, key, times=1, delay_ms=60):
        if times <= 0:
            return
        self.log(f"key {key} x{times}")
        self.desktop.xdotool("key", "--delay", str(delay_ms), *([key] * times))

    def type_into(self, name, text):
        """Clicks the box, selects what it holds and types `text`, then Tab (the value is taken)."""
        n = self.click(name, role="spin button")
        self.desktop.xdotool("key", "ctrl+a")
        self.desktop.xdotool("type", "--delay", "40", "--", text)
        self.desktop.xdotool("key", "Tab")
        self.log(f"typed '{text}' into '{name}': it shows '{self.text_of(n)}'")
        return n

    def wait_for(self, what, predicate, timeout=15.0, poll=0.2):
        """Polls predicate() until it returns a truthy value; fails naming `what`."""
        deadline = time.monotonic() + timeout
        last = None
        while True:
            try:
                last = predicate()
            except PersonError:
                last = None
            if last:
                return last
            if time.monotonic() >= deadline:
                raise PersonError(f"timed out after {timeout:.0f} s waiting for {what}; now: {self.summary()}")
            time.sleep(poll)

    def wait_text(self, name, pattern, timeout=15.0):
        rx = re.compile(pattern)

        def ok():
            t = self.read_or_empty(name)
            return t if rx.search(t) else None

        return self.wait_for(f"'{name}' to match /{pattern}/", ok, timeout)

    def summary(self):
        parts = []
        for name in ("Robot state", "Instruction", "Measurement", "Notice", "Status message", "Alignment guidance"):
            try:
                parts.append(f"{name}='{self.read_or_empty(name)}'")
            except Exception as e:  # a dying application
                parts.append(f"{name}=<{e}>")
        try:
            parts.append(f"step='{self.current_step()}'")
        except Exception:
            pass
        return "; ".join(parts)

    def step(self, title):
        """Marks a step of the scenario: logged, and a screenshot when asked for."""
        self.step_no += 1
        self.log(f"--- step {self.step_no}: {title} | {self.summary()}")
        if self.shots:
            slug = re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")[:48]
            time.sleep(0.3)  # let the views paint the step
            self.desktop.screenshot(os.path.join(self.shots, f"{self.step_no:02d}-{slug}.png"))

    # -- diagnostics -------------------------------------------------------------------------
    def dump(self, path, seconds=45):
        self._dump_deadline = time.monotonic() + seconds
        with open(path, "w", encoding="utf-8") as f:
            self._dump(self.app, f, 0)

    def _dump(self, n, f, depth):
        if time.monotonic() > self._dump_deadline:
            f.write(f"{'  ' * depth}... (dump cut after its time limit)\n")
            return
        try:
            role, name = n.getRoleName(), n.name
            ext = self.extents(n) if "Component" in n.get_interfaces() else None
            st = n.getState()
            flags = "".join(c for c, s in (("S", pyatspi.STATE_SHOWING), ("E", pyatspi.STATE_ENABLED),
                                           ("F", pyatspi.STATE_FOCUSED)) if st.contains(s))
            text = self.text_of(n) if "Text" in n.get_interfaces() else ""
            f.write(f"{'  ' * depth}{role} '{name}' [{flags}] {ext} {text!r}\n")
            count = n.childCount
        except Exception as e:
            f.write(f"{'  ' * depth}<gone: {e}>\n")
            return
        if count > MAX_CHILDREN or (count and role in self.SKIP_ROLES):
            f.write(f"{'  ' * (depth + 1)}... {count} children\n")
            return
        for i in range(count):
            self._dump(n.getChildAtIndex(i), f, depth + 1)
