"""The scenarios: what a person does at the console, step by step (see README.md)."""

import os
import re
import time

from person import KEY_STEP_DEG, PersonError

APP = "needlesteer-console"
DIRECTION_KEYS = {"right": "Right", "left": "Left", "forward": "Up", "back": "Down"}
GUIDANCE_RX = re.compile(r"(left|right|forward|back) ([0-9]+(\.[0-9]+)?)\u00b0")
DEPTH_RX = re.compile(r"Depth (-?[0-9]+(\.[0-9]+)?) mm")
TIP_RX = re.compile(r"tip (-?[0-9]+(\.[0-9]+)?) mm from the target")


def start_console(p, desk, console, extra=(), width=None):
    """The real console, simulated rig, default configuration, nothing recorded; its window
    filling the screen (as a maximised window would: there is no window manager), or its left
    `width` pixels (the rest a second screen)."""
    session = os.path.join(desk.root, "session.nsr")
    p.log(f"starting {console} on {desk.env['DISPLAY']} ({desk.width}x{desk.height})")
    proc = desk.spawn_app("console", [console, "--default-layout", "--session", session, *extra])
    p.proc = proc
    p.wait_app(timeout=60, proc=proc)
    p.find("Set target", "push button", timeout=60, showing=False)
    wid = p.wait_for("the console's X window",
                     lambda: desk.xdotool("search", "--onlyvisible", "--name", "NeedleSteer console").split(),
                     timeout=30)[0]
    desk.xdotool("windowmove", "--sync", wid, "0", "0")
    desk.xdotool("windowsize", "--sync", wid, str(width or desk.width), str(desk.height))
    desk.xdotool("windowfocus", "--sync", wid)
    time.sleep(1.0)  # the layout settles, the views paint
    p.wid = wid
    p.log("the console's window fills the screen")
    return proc


def case_tree(p, desk, console):
    """Not a test: starts the console and prints its accessibility tree (for writing tests)."""
    start_console(p, desk, console)
    path = os.path.join(desk.root, "tree.txt")
    p.dump(path)
    print(open(path, encoding="utf-8").read())
    p.step("tree")


# -- readings ------------------------------------------------------------------------------------
def measurement(p):
    text = p.read_or_empty("Measurement")
    depth, tip = DEPTH_RX.search(text), TIP_RX.search(text)
    return (float(depth.group(1)) if depth else None, float(tip.group(1)) if tip else None, text)


def robot_state(p):
    return p.read_or_empty("Robot state")


def no_refusal(p, where):
    for name in ("Notice", "Status message"):
        t = p.read_or_empty(name)
        if t.startswith("Refused"):
            raise PersonError(f"{where}: '{name}' says '{t}'")


def set_target(p, x, y, z):
    """Types the target into the three boxes and clicks Set target; the boxes must still show
    what was typed afterwards (the plan taken is what the person typed, not overwritten)."""
    for axis, v in zip("xyz", (x, y, z)):
        p.type_into(f"Target {axis} in millimetres", f"{v:g}")
    p.click("Set target")
    time.sleep(1.0)
    for axis, v in zip("xyz", (x, y, z)):
        shown = p.read(f"Target {axis} in millimetres", "spin button")
        number = re.search(r"-?[0-9]+(\.[0-9]+)?", shown)
        if not number or abs(float(number.group(0)) - v) > 0.05:
            raise PersonError(f"after Set target the '{axis}' box shows '{shown}', not the {v:g} mm typed "
                              f"(the typed target was overwritten); {p.summary()}")


def engage(p):
    p.click("Engage")
    p.wait_for("the robot to engage (Robot state 'Engaged...')",
               lambda: re.search(r"(?i)\bengaged\b", robot_state(p)), timeout=20)


def align(p, max_rounds=6):
    """Follows the 'Alignment guidance' reading: N presses of the named arrow key per direction,
    N = amount / key step; a handful of rounds must reach 'Aligned'."""
    for round_no in range(1, max_rounds + 1):
        text = p.read("Alignment guidance", timeout=10)
        p.log(f"guidance (round {round_no}): {text}")
        if text.startswith("Aligned"):
            return round_no
        moves = GUIDANCE_RX.findall(text)
        if not moves:
            raise PersonError(f"'Alignment guidance' says '{text}': neither 'Aligned' nor a direction and amount "
                              "(left|right|forward|back N\u00b0)")
        for word, amount, _ in moves:
            presses = min(80, max(1, round(float(amount) / KEY_STEP_DEG)))
            p.key(DIRECTION_KEYS[word], presses)
        time.sleep(1.5)  # the slave follows the master (rate-limited)
    text = p.read("Alignment guidance")
    if text.startswith("Aligned"):
        return max_rounds
    raise PersonError(f"not aligned after {max_rounds} rounds of following the guidance: '{text}'")


def insert_to(p, depth_mm, max_presses=200):
    """PgUp until the needle is at `depth_mm` (or the step moves on by itself)."""
    start_step = p.current_step()
    presses = 0
    last = measurement(p)[0] or 0.0
    per_press = None
    while presses < max_presses:
        depth, tip, text = measurement(p)
        if depth is None:
            break  # the step moved on (its measurement is no longer the depth)
        if depth >= depth_mm - 0.3:
            return depth
        n = 1 if per_press is None else max(1, min(10, int((depth_mm - depth) / per_press * 0.7)))
        p.key("Prior", n)
        presses += n
        time.sleep(0.8)
        new = measurement(p)[0]
        if new is not None and per_press is None and new > last + 0.05:
            per_press = new - last
        last = new if new is not None else last
        if p.current_step() != start_step:
            break
    return measurement(p)[0]


def retract_out(p, max_presses=200):
    presses = 0
    while presses < max_presses:
        depth, _, _ = measurement(p)
        if depth is not None and depth <= 0.05:
            return
        if depth is None and p.current_step().startswith("Done"):
            return
        p.key("Next", 10)
        presses += 10
        time.sleep(0.8)
    raise PersonError(f"the needle is not out after {presses} PgDn presses: {p.summary()}")


def advance_to_retract(p, max_clicks=4):
    """Next step (click) from Insert through Check (and Steer if offered) until Retract."""
    for _ in range(max_clicks):
        step = p.current_step()
        p.log(f"current step: {step}")
        if step.startswith(("Retract", "Done")):
            return step
        if not step.startswith(("Insert", "Check", "Steer")):
            raise PersonError(f"unexpected step '{step}' after the insertion")
        p.click("Next step")
        p.wait_for(f"the step to move on from '{step}'", lambda: p.current_step() != step, timeout=10)
    return p.current_step()


def to_done(p):
    """Retract (click, when offered), PgDn until the needle is out, and the step list at Done."""
    if p.current_step().startswith("Done"):
        return
    retract_btn = p.find("Retract", "push button")
    if p.is_enabled(retract_btn):
        p.click("Retract")
        p.wait_for("the step list at 'Retract'", lambda: p.current_step().startswith(("Retract", "Done")),
                   timeout=10)
    if not p.current_step().startswith(("Retract", "Done")):
        raise PersonError(f"no way to retract from step '{p.current_step()}': the Retract button is disabled")
    retract_out(p)
    p.wait_for("the step list to reach 'Done'", lambda: p.current_step().startswith("Done"), timeout=20)


# -- scenarios -----------------------------------------------------------------------------------
def case_procedure(p, desk, console):
    """a. The whole procedure to Done with an off-axis target, aligned by following the guidance."""
    start_console(p, desk, console)
    p.step("console started")
    if not p.read("Instruction"):
        raise PersonError("the 'Instruction' label is empty at the start")
    set_target(p, 10, -8, -60)
    p.wait_text("Instruction", r"(?i)align|point", timeout=10)
    no_refusal(p, "after Set target (10, -8, -60) mm")
    p.step("target set")
    engage(p)
    p.step("engaged")
    rounds = align(p)
    p.log(f"aligned in {rounds} round(s)")
    p.step("aligned")
    p.click("Lock orientation")
    p.wait_for("'Robot state' to say insert", lambda: "insert" in robot_state(p).lower(), timeout=10)
    p.step("orientation locked")
    target_depth = (10**2 + 8**2 + 60**2) ** 0.5
    depth = insert_to(p, target_depth - 0.2)
    p.log(f"inserted to {depth} mm")
    _, tip, text = measurement(p)
    p.step("at the target")
    notice = p.read_or_empty("Notice")
    reached = "Target reached" in notice or "Target reached" in p.read_or_empty("Status message")
    if depth is not None and depth < 10:
        raise PersonError(f"the needle did not go in with PgUp: {text}")
    p.log(f"notice at the target: '{notice}' (announced: {reached})")
    advance_to_retract(p)
    p.step("retract")
    to_done(p)
    p.step("done")
    if "complete" not in p.read("Instruction").lower() and "out" not in p.read("Instruction").lower():
        raise PersonError(f"Done but the instruction says '{p.read('Instruction')}'")
    if not reached and not re.search(r"(?i)target reached", p.read_or_empty("Notice") + p.read_or_empty("Status message")):
        raise PersonError("reaching the target was never announced in 'Notice' / 'Status message'")


def case_estop(p, desk, console):
    """b. An emergency stop at 10 mm (Esc, then again with the button) and the recovery to Done."""
    start_console(p, desk, console)
    set_target(p, 0, 0, -50)
    engage(p)
    if p.current_step().startswith("Align"):  # on the home axis the target needs no aiming
        align(p)
    p.click("Lock orientation")
    p.wait_for("'Robot state' to say insert", lambda: "insert" in robot_state(p).lower(), timeout=10)
    insert_to(p, 10)
    p.step("at 10 mm")
    for how in ("Esc key", "button"):
        if how == "Esc key":
            p.key("Escape")
        else:
            p.click("Emergency stop")
        p.wait_for("'Robot state' to say emergency stop", lambda: "emergency" in robot_state(p).lower(), timeout=10)
        p.step(f"emergency stop ({how})")
        depth_before = measurement(p)[0]
        p.key("Prior", 5)
        time.sleep(1.0)
        depth_after = measurement(p)[0]
        if depth_before is not None and depth_after is not None and depth_after > depth_before + 0.2:
            raise PersonError(f"the needle moved during the stop: {depth_before} -> {depth_after} mm")
        instruction = p.read_or_empty("Instruction")
        if "Push the handle" in instruction:
            raise PersonError(f"during the stop the instruction still says '{instruction}'")
        p.click("Release emergency stop", timeout=10)
        p.wait_for("'Re-arm' to become usable", lambda: p.is_enabled(p.find("Re-arm", "push button")), timeout=10)
        p.step(f"stop released ({how})")
        p.click("Re-arm")
        p.wait_for("the robot to be ready after Re-arm", lambda: "emergency" not in robot_state(p).lower(),
                   timeout=15)
        engage(p)
        p.step(f"re-armed and engaged ({how})")
        # Engaged with the needle in, the robot is back in Insert (or Steer): lock only from Steer.
        if how == "Esc key" and "insert" not in robot_state(p).lower():
            p.click("Lock orientation")  # back to inserting, for the second stop
            p.wait_for("'Robot state' to say insert", lambda: "insert" in robot_state(p).lower(), timeout=10)
    to_done(p)
    p.step("done after the stops")


def case_clutch(p, desk, console):
    """c. A clutch mid-insertion: handle moves do not move the needle while clutched."""
    start_console(p, desk, console)
    set_target(p, 0, 0, -50)
    engage(p)
    if p.current_step().startswith("Align"):  # on the home axis the target needs no aiming
        align(p)
    p.click("Lock orientation")
    p.wait_for("'Robot state' to say insert", lambda: "insert" in robot_state(p).lower(), timeout=10)
    insert_to(p, 12)
    before = measurement(p)[0]
    p.key("c")
    p.wait_for("the clutch ('Release clutch' button)", lambda: p.exists("Release clutch", "push button")
               and p.is_showing(p.find("Release clutch", "push button")), timeout=10)
    p.step("clutched by the C key")
    p.key("Prior", 8)
    time.sleep(1.5)
    during = measurement(p)[0]
    if before is None or during is None or abs(during - before) > 0.3:
        raise PersonError(f"the needle moved while clutched: {before} -> {during} mm")
    p.key("Left", 4)
    time.sleep(1.0)
    p.click("Release clutch")
    p.wait_for("the clutch released ('Clutch' button)", lambda: p.exists("Clutch", "push button"), timeout=10)
    p.step("clutch released by the button")
    p.key("Prior", 4)
    time.sleep(1.5)
    after = measurement(p)[0]
    if after is None or after < during + 0.5:
        raise PersonError(f"after the clutch was released the handle no longer inserts: {during} -> {after} mm")
    to_done(p)


def case_unreachable(p, desk, console):
    """d. An unreachable target refused, with its reason where the person is looking."""
    start_console(p, desk, console)
    set_target(p, 60, 0, -40)
    notice = p.wait_text("Notice", r"^Refused", timeout=10)
    status = p.wait_text("Status message", r"^Refused", timeout=10)
    p.step("unreachable target refused")
    for where, text in (("Notice", notice), ("Status message", status)):
        if not re.search(r"reach", text):
            raise PersonError(f"'{where}' refuses without saying why: '{text}'")
    if not p.current_step().startswith("Set the target"):
        raise PersonError(f"the refused plan moved the procedure to '{p.current_step()}'")


CONTRACT = [("Set target", "push button"), ("Engage", "push button"), ("Clutch", "push button"),
            ("Lock orientation", "push button"), ("Next step", "push button"), ("Retract", "push button"),
            ("Target x in millimetres", "spin button"), ("Target y in millimetres", "spin button"),
            ("Target z in millimetres", "spin button"), ("Instruction", "label"), ("Measurement", "label"),
            ("Procedure steps", "list"), ("Emergency stop", "push button"),
            ("Robot state", "label"), ("Status message", "label"), ("Targeting view", None),
            ("Alignment guidance", "label"), ("Master tilt x (deg)", "slider"), ("Master tilt y (deg)", "slider"),
            ("Master roll z (deg)", "slider"), ("Handle (mm)", "slider")]


def case_layout(p, desk, console):
    """e. Every control of the contract showing, inside the window and its parents, clickable."""
    start_console(p, desk, console)
    p.step(f"layout {desk.width}x{desk.height} at the start")
    wx, wy, ww, wh = p.extents(p.window())
    problems = []
    if wx < 0 or wy < 0 or wx + ww > desk.width or wy + wh > desk.height:
        problems.append(f"the window {wx},{wy} {ww}x{wh} is larger than the screen {desk.width}x{desk.height}")
    for name, role in CONTRACT:
        try:
            n = p.find(name, role, timeout=3)
        except PersonError as e:
            problems.append(str(e))
            continue
        x, y, w, h = p.extents(n)
        x1, y1, x2, y2 = p.visible_rect(n)
        if w <= 0 or h <= 0:
            problems.append(f"'{name}' has no size ({w}x{h})")
        elif (x2 - x1, y2 - y1) != (w, h) or x < wx or y < wy or x + w > wx + ww or y + h > wy + wh:
            problems.append(f"'{name}' at {x},{y} {w}x{h} is clipped: visible {x1},{y1}..{x2},{y2} "
                            f"in the window {wx},{wy} {ww}x{wh}")
    if problems:
        raise PersonError(f"layout {desk.width}x{desk.height}: " + "; ".join(problems))
    # Stopped at this size: the way back (Release emergency stop, Re-arm) is on screen and works
    # (centre() refuses a control that is clipped; the Now panel shows both while stopped).
    p.key("Escape")
    p.wait_for("the emergency stop", lambda: "emergency" in robot_state(p).lower(), timeout=10)
    p.step(f"layout {desk.width}x{desk.height} stopped")
    p.click("Release emergency stop", timeout=10)
    p.wait_for("'Re-arm' to become usable", lambda: p.is_enabled(p.find("Re-arm", "push button")), timeout=10)
    p.click("Re-arm")
    p.wait_for("the robot to be ready after Re-arm", lambda: "emergency" not in robot_state(p).lower(), timeout=15)
    # Clickable at this size: real clicks on the operator buttons do what they say.
    engage(p)
    p.step(f"layout {desk.width}x{desk.height} engaged")
    p.click("Clutch")
    p.wait_for("the clutch ('Release clutch')", lambda: p.exists("Release clutch", "push button"), timeout=10)
    p.click("Release clutch")
    p.wait_for("the clutch released", lambda: p.exists("Clutch", "push button"), timeout=10)
    p.step(f"layout {desk.width}x{desk.height} clicked")


# -- the Images window (issue 12) ----------------------------------------------------------------
ROBOT_RX = re.compile(r"robot \((-?[0-9]+(?:\.[0-9]+)?), (-?[0-9]+(?:\.[0-9]+)?), (-?[0-9]+(?:\.[0-9]+)?)\) mm")
SLICE_VIEWS = ("Axial view", "Sagittal view", "Coronal view", "Needle in plane view", "Needle at 90 deg view",
               "Transverse at tip view")
CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "resources", "config",
                      "default-rig.json")


def almond_mm():
    """Where the default rig's phantom has its almond (robot frame, mm): what the person looks for
    on the CT (the brighter ellipsoid; the case aims at its configured centre)."""
    import json
    with open(CONFIG, encoding="utf-8") as f:
        return tuple(float(v) for v in json.load(f)["phantom"]["target"]["centre_mm"])


def choose_menu(p, menu, item):
    """A click on the menu bar's `menu`, then on its `item` (the menus are not in the index)."""
    win = p.window()
    bar = next((c for c in (win.getChildAtIndex(i) for i in range(win.childCount))
                if c is not None and c.getRoleName() == "menu bar"), None)
    if bar is None:
        raise PersonError("the console's window has no menu bar in the accessibility tree")
    entry = next((c for c in (bar.getChildAtIndex(i) for i in range(bar.childCount))
                  if c is not None and c.name.replace("&", "") == menu), None)
    if entry is None:
        names = [bar.getChildAtIndex(i).name for i in range(bar.childCount)]
        raise PersonError(f"no '{menu}' in the menu bar: {names}")
    cx, cy = p.centre(entry, f"menu '{menu}'")
    p.log(f"click menu '{menu}' at ({cx}, {cy})")
    p.desktop.xdotool("mousemove", "--sync", str(cx), str(cy), "click", "1")

    def shown_item():
        roots = [entry] + [p.app.getChildAtIndex(i) for i in range(p.app.childCount)]
        for root in roots:
            if root is None or (root is not entry and root.getRoleName() not in ("menu", "popup menu", "window")):
                continue
            for n in p.nodes(root):
                try:
                    if n.name == item and "menu item" in n.getRoleName() and p.is_showing(n):
                        return n
                except Exception:
                    pass
        return None
    n = p.wait_for(f"'{item}' in the open '{menu}' menu", shown_item, timeout=10)
    x, y, w, h = p.extents(n)
    p.log(f"click menu item '{item}' at ({x + w // 2}, {y + h // 2})")
    p.desktop.xdotool("mousemove", "--sync", str(x + w // 2), str(y + h // 2), "click", "1")


def x_window(desk, name):
    """The visible X windows titled `name` (a regular expression), or None."""
    from desktop import DesktopError
    try:
        return desk.xdotool("search", "--onlyvisible", "--name", name).split() or None
    except DesktopError:  # xdotool search fails when it finds nothing
        return None


def crosshair_robot(p):
    text = p.read("Crosshair")
    m = ROBOT_RX.search(text)
    if not m:
        raise PersonError(f"'Crosshair' says '{text}': no robot position (is the image registered?)")
    return tuple(float(v) for v in m.groups()), text


def solve3(cols, d):
    """x with sum_k x_k cols[k] = d (Cramer's rule; cols are 3-vectors)."""
    def det(a, b, c):
        return (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]))
    D = det(*cols)
    if abs(D) < 1e-9:
        raise PersonError(f"the crosshair's keys do not move it in three directions: {cols}")
    return [det(*(d if j == k else cols[j] for j in range(3))) / D for k in range(3)]


def walk_crosshair_to(p, target, rounds=4):
    """Arrows (in the slice) and PgUp/PgDn (slice to slice) until the crosshair's robot readout is
    at `target` (mm): one press of each read first (what a key does), then the presses counted."""
    KEYS = (("Right", "Left"), ("Up", "Down"), ("Prior", "Next"))
    cur, _ = crosshair_robot(p)
    cols = []
    for plus, _minus in KEYS:
        p.key(plus)
        new = p.wait_for(f"the crosshair to move with {plus}",
                         lambda: (lambda r: r if r != cur else None)(crosshair_robot(p)[0]), timeout=5)
        cols.append(tuple(n - c for n, c in zip(new, cur)))
        cur = new
    p.log(f"one key press moves the crosshair by {cols} mm (Right, Up, PgUp)")
    for round_no in range(rounds):
        d = [t - c for t, c in zip(target, cur)]
        presses = [round(x) for x in solve3(cols, d)]
        if not any(presses):
            break
        for (plus, minus), n in zip(KEYS, presses):
            p.key(plus if n > 0 else minus, min(abs(n), 120), delay_ms=30)
        time.sleep(0.5)
        cur, text = crosshair_robot(p)
        p.log(f"crosshair (round {round_no + 1}): {text}")
    err = sum((t - c) ** 2 for t, c in zip(target, cur)) ** 0.5
    if err > 1.0:
        raise PersonError(f"the crosshair is {err:.2f} mm from the target {target} mm after {rounds} rounds: {cur}")
    return cur, err


def shoot_views(p, desk, tag):
    """With --screenshots: the screen, and each image view and the slave's 3D view cut out of it."""
    if not p.shots:
        return
    os.makedirs(p.shots, exist_ok=True)
    screen = os.path.join(p.shots, f"images-{tag}-screen.png")
    desk.screenshot(screen)
    import subprocess
    for name in SLICE_VIEWS + ("Slave robot and phantom",):
        try:
            x, y, w, h = p.extents(p.find(name, timeout=3))
        except PersonError:
            continue
        slug = re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")
        subprocess.run(["convert", screen, "-crop", f"{w}x{h}+{x}+{y}", "+repage",
                        os.path.join(p.shots, f"images-{tag}-{slug}.png")], check=False, timeout=30)


def rearm_after_fault(p):
    """A fault whose causes are gone (on this loaded 2-core machine the loop's watchdog can trip
    while the Images window first renders): read its reason, Re-arm as a person would."""
    if "fault" not in robot_state(p).lower():
        return False
    p.faults = getattr(p, "faults", 0) + 1
    p.log(f"the rig faulted ({p.faults}): '{robot_state(p)}', instruction '{p.read_or_empty('Instruction')}'; "
          f"reason '{next((e['name'] for e in p.entries if e['name'].startswith('Reason: ')), '?')}': Re-arm")
    p.click("Re-arm", timeout=10)
    p.wait_for("the robot to be ready after Re-arm", lambda: "fault" not in robot_state(p).lower(), timeout=15)
    return True


def case_images(p, desk, console):
    """f. Planned on the phantom's CT: View > Images, Phantom CT, registered by the rig's beads,
    the almond picked on the axial slice (a right click gives the view the focus, the crosshair is
    walked there by keys, Enter picks), then engage, align, lock, insert to it; reached, announced."""
    half = desk.width // 2 if desk.width >= 2000 else desk.width
    start_console(p, desk, console, width=half)
    choose_menu(p, "View", "Images")
    wid = p.wait_for("the Images window (View > Images)", lambda: x_window(desk, "^Images$"), timeout=20)[0]
    if half < desk.width:  # the second screen
        desk.xdotool("windowmove", "--sync", wid, str(half), "0")
        desk.xdotool("windowsize", "--sync", wid, str(desk.width - half), str(desk.height))
    time.sleep(1.0)
    p.index()  # the Images window's controls
    p.step("Images window open (View menu)")
    p.click("Phantom CT")
    p.wait_text("Loaded image", r"^Phantom CT: ", timeout=30)
    p.wait_text("Registration", r"found", timeout=10)
    p.click("Use simulated rig's bead positions")
    p.wait_text("Registration", r"^Robot positions: ", timeout=10)
    p.click("Register")
    reg = p.wait_text("Registration", r"^(Registered|Refused)", timeout=10)
    if not reg.startswith("Registered"):
        raise PersonError(f"the registration was refused: '{reg}'")
    fre = float(re.search(r"FRE ([0-9.]+) mm", reg).group(1))
    loaded = p.read("Loaded image")
    if not re.search(r"registered to the robot \(by [0-9]+ fiducials", loaded):
        raise PersonError(f"after Register the image is not shown as registered by its fiducials: '{loaded}'")
    p.log(f"registered: {reg}")
    if fre > 0.5:
        raise PersonError(f"FRE {fre} mm: the phantom's beads should register within 0.5 mm")
    p.step("registered")
    # The registration gave the loop the image's vessel: the Now panel (and the Status panel) show
    # the needle's distance to it, a number (the lines were hidden until now: look again).
    time.sleep(1.0)
    p.index()
    now = p.wait_text("Vessel clearance", r"^Distance to vessel: -?[0-9]+\.[0-9] mm$", timeout=15)
    status = p.wait_text("Status vessel clearance", r"^Distance to vessel: -?[0-9]+\.[0-9] mm$", timeout=15)
    away = float(re.search(r"(-?[0-9.]+) mm", now).group(1))
    p.log(f"after registering, the Now panel says '{now}', the Status panel '{status}'")
    if away <= 0:
        raise PersonError(f"the needle at home is reported {away} mm from the vessel: it should be clear of it")
    p.step("distance to vessel shown")

    target = almond_mm()
    desk.xdotool("windowfocus", "--sync", wid)
    cx, cy = p.centre(p.find("Axial view"), "the Axial view")
    p.log(f"right click on the Axial view at ({cx}, {cy}): the focus, no pick")
    desk.xdotool("mousemove", "--sync", str(cx), str(cy), "click", "3")
    p.wait_text("Crosshair", r"^Axial crosshair: ", timeout=10)
    at, err = walk_crosshair_to(p, target)
    p.log(f"crosshair {err:.2f} mm from the almond's centre {target} mm")
    p.key("Return")
    picked = p.wait_text("Picked point", r"sent as the target", timeout=10)
    m = ROBOT_RX.search(picked)
    if not m:
        raise PersonError(f"'Picked point' says '{picked}': no robot position")
    planned = tuple(float(v) for v in m.groups())
    p.log(f"picked: {picked}")
    p.wait_for("the procedure to leave 'Set the target'", lambda: not p.current_step().startswith("Set the target"),
               timeout=10)
    no_refusal(p, f"after the pick at {planned} mm")
    tre = re.search(r"predicted TRE at the target ([0-9.]+) mm", p.read("Registration"))
    if not tre:
        raise PersonError(f"no predicted TRE at the picked target: '{p.read('Registration')}'")
    p.log(f"predicted TRE at the target: {tre.group(1)} mm")
    p.step("target picked on the axial slice")
    shoot_views(p, desk, "planned")

    desk.xdotool("windowfocus", "--sync", p.wid)  # the virtual master's keys are the console's
    time.sleep(0.5)
    rearm_after_fault(p)
    engage(p)
    if p.current_step().startswith("Align"):
        align(p)
    p.step("engaged and aligned")
    p.click("Lock orientation")
    p.wait_for("'Robot state' to say insert", lambda: "insert" in robot_state(p).lower(), timeout=10)
    depth_wanted = sum(v * v for v in planned) ** 0.5
    depth = insert_to(p, depth_wanted - 0.2)
    p.log(f"inserted to {depth} mm (the picked target {depth_wanted:.1f} mm from the RCM); "
          f"'{p.read_or_empty('Vessel clearance')}'")
    reached = re.search(r"(?i)target reached", p.read_or_empty("Notice") + p.read_or_empty("Status message"))
    p.step("at the picked target")
    shoot_views(p, desk, "at-target")
    reached = reached or re.search(r"(?i)target reached", p.read_or_empty("Notice") + p.read_or_empty("Status message"))
    for attempt in range(3):
        try:
            if rearm_after_fault(p):
                engage(p)
            advance_to_retract(p)
            to_done(p)
            break
        except PersonError:
            if attempt == 2 or "fault" not in robot_state(p).lower():
                raise
    p.step("done")
    if not reached:
        raise PersonError("reaching the picked target was never announced in 'Notice' / 'Status message'")


# -- the Navigation plans window (issue 13) ------------------------------------------------------
GOOD_PLAN_MM = (6.0, -4.0, -40.0)  # inside the slave's workspace
BAD_PLAN_MM = (60.0, 0.0, -40.0)   # 56 deg off the slave's axis: beyond the tilt cone


def free_port():
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def plan_rows(p):
    """The rows of the 'Received plans' list as a person reads them: [sender, type, target, check]."""
    tree = p.find("Received plans", showing=True)
    try:
        table = tree.queryTable()
        return [[table.getAccessibleAt(r, c).name for c in range(table.nColumns)] for r in range(table.nRows)]
    except NotImplementedError:
        cells = [tree.getChildAtIndex(i) for i in range(tree.childCount)]
        names = [c.name for c in cells if c is not None and c.getRoleName() != "column header"]
        return [names[i:i + 4] for i in range(0, len(names), 4)]


def wait_rows(p, what, predicate, timeout=20):
    return p.wait_for(what, lambda: (lambda rows: rows if predicate(rows) else None)(plan_rows(p)), timeout=timeout)


def row_of(rows, target_mm):
    text = "({:.1f}, {:.1f}, {:.1f}) mm".format(*target_mm)
    return next((r for r in rows if len(r) == 4 and r[2] == text), None)


def click_row(p, target_mm):
    """A click on the row of the plan for `target_mm` (its Target cell); whether the row is selected after it."""
    import pyatspi
    text = "({:.1f}, {:.1f}, {:.1f}) mm".format(*target_mm)
    table = p.find("Received plans", showing=True).queryTable()
    row = next((r for r in range(table.nRows) if table.getAccessibleAt(r, 2).name == text), None)
    if row is None:
        raise PersonError(f"no row for the plan {text} in 'Received plans'")
    cell = table.getAccessibleAt(row, 2)
    cx, cy = p.centre(cell, f"the plan {text}")
    p.log(f"click on the plan {text} at ({cx}, {cy})")
    p.desktop.xdotool("mousemove", "--sync", str(cx), str(cy), "click", "1")
    time.sleep(0.5)
    return table.getAccessibleAt(row, 2).getState().contains(pyatspi.STATE_SELECTED)


def case_navigation(p, desk, console):
    """g. Plans from the navigation software: the console started with --igtl PORT; View >
    Navigation plans (real clicks); a peer sends a TargetToRobot inside the workspace and one
    outside (raw OpenIGTLink bytes); both are listed, the bad one with its refusal reason; Apply
    plan (a real click) sets the good target in the console (the target boxes, the step list), the
    peer is answered 'applied', and the robot is not engaged by it."""
    from igtl_peer import NavigationPeer, transform
    half = desk.width // 2 if desk.width >= 2000 else desk.width
    port = free_port()
    start_console(p, desk, console, extra=("--igtl", str(port)), width=half)
    choose_menu(p, "View", "Navigation plans")
    wid = p.wait_for("the Navigation plans window (View > Navigation plans)",
                     lambda: x_window(desk, "^Navigation plans$"), timeout=20)[0]
    if half < desk.width:  # the second screen
        desk.xdotool("windowmove", "--sync", wid, str(half), "0")
        desk.xdotool("windowsize", "--sync", wid, str(desk.width - half), "480")
    time.sleep(1.0)
    p.index()  # the window's controls
    rearm_after_fault(p)  # the loop's watchdog trips under load while the windows first render
    rows = wait_rows(p, "'No plan waiting' in the empty list",
                     lambda rs: any("No plan waiting" in c for r in rs for c in r))
    p.log(f"the list before any plan: {rows}")
    p.step("Navigation plans window open (View menu)")

    peer = NavigationPeer(port, p.log)
    try:
        peer.send(transform("TargetToRobot", GOOD_PLAN_MM))
        good_reply = p.wait_for("the console's 'awaiting-confirm' reply to the good plan",
                                lambda: peer.reply("TargetToRobot", "awaiting-confirm"), timeout=20)
        peer.send(transform("TargetToRobot", BAD_PLAN_MM))
        bad_reply = p.wait_for("the console's 'out-of-workspace' reply to the bad plan",
                               lambda: peer.reply("TargetToRobot", "out-of-workspace"), timeout=20)
        p.log(f"replies: {good_reply[1:]}; {bad_reply[1:]}")
        rows = wait_rows(p, "both plans in 'Received plans'",
                         lambda rs: row_of(rs, GOOD_PLAN_MM) and row_of(rs, BAD_PLAN_MM))
        p.log(f"the list: {rows}")
        good, bad = row_of(rows, GOOD_PLAN_MM), row_of(rows, BAD_PLAN_MM)
        if good[1] != "TargetToRobot" or not good[3].startswith("reachable"):
            raise PersonError(f"the good plan's row is {good}: expected TargetToRobot, 'reachable ...'")
        if not re.match(r"Refused: out-of-workspace: tilt-limit: .*beyond the tilt limit", bad[3]):
            raise PersonError(f"the bad plan's row is {bad}: expected its refusal reason "
                              "('Refused: out-of-workspace: tilt-limit: ... beyond the tilt limit ...')")
        if not good[0].startswith("127.0.0.1:"):
            raise PersonError(f"the good plan's sender is '{good[0]}', not the peer's address")
        if not p.is_enabled(p.find("Apply plan", "push button")):
            raise PersonError("'Apply plan' is not enabled with a plan waiting in step Set the target")
        if not p.current_step().startswith("Set the target"):
            raise PersonError(f"a received plan moved the procedure to '{p.current_step()}' before it was applied")
        rearm_after_fault(p)
        p.step("both plans listed, the refusal with its reason")

        if click_row(p, BAD_PLAN_MM):
            raise PersonError("the refused plan's row could be selected (it cannot be applied)")
        if not click_row(p, GOOD_PLAN_MM):
            raise PersonError("a click on the good plan's row did not select it")
        p.step("the good plan selected")
        p.click("Apply plan")
        applied = p.wait_for("the console's 'applied' reply", lambda: peer.reply("TargetToRobot", "applied"),
                             timeout=20)
        p.log(f"reply: {applied[1:]}")
        p.index()  # the note under the list shows now (hidden while empty)
        note = p.wait_text("Plan review note", r"^Applied #1 TargetToRobot", timeout=10)
        p.log(f"note: {note}")
        p.wait_for("the procedure to leave 'Set the target'",
                   lambda: not p.current_step().startswith("Set the target"), timeout=15)
        for axis, v in zip("xyz", GOOD_PLAN_MM):
            shown = p.read(f"Target {axis} in millimetres", "spin button")
            number = re.search(r"-?[0-9]+(\.[0-9]+)?", shown)
            if not number or abs(float(number.group(0)) - v) > 0.05:
                raise PersonError(f"after Apply plan the console's '{axis}' box shows '{shown}', not {v:g} mm")
        no_refusal(p, "after Apply plan")
        state = robot_state(p)
        if re.search(r"(?i)\bengaged\b", state):
            raise PersonError(f"Apply plan engaged the robot: 'Robot state' says '{state}'")
        rows = plan_rows(p)
        if row_of(rows, GOOD_PLAN_MM) or not row_of(rows, BAD_PLAN_MM):
            raise PersonError(f"after Apply plan the list is {rows}: the applied plan should be gone, "
                              "the refused one still shown")
        p.log(f"target set: step '{p.current_step()}', notice '{p.read_or_empty('Notice')}', state '{state}'")
        p.step("the good plan applied: the target set in the console")
    finally:
        peer.close()
