"""Drive a notebook's widgets through a live kernel, the way a front-end does.

A real ``python3`` kernel is started with ``jupyter_client``; the notebook's code cells run in
it one by one. Every widget a cell displays (a ``application/vnd.jupyter.widget-view+json``
output) is then driven: its first control gets a front-end-style comm ``update`` (a slider moves
by one step, a dropdown picks the next option, a checkbox flips), and, where the widget has a
button and the change alone drew nothing, the button gets a ``click``. What the kernel publishes
in reply is counted: a new image is a ``display_data`` with an image (the widget's ``Output``
redrawing) or a new ``value`` of an image widget, different from every image shown before.
"""
from __future__ import annotations

import hashlib
import os
import queue
import time
from dataclasses import dataclass, field
from pathlib import Path

WIDGET_MIME = "application/vnd.jupyter.widget-view+json"
IMAGE_MIMES = ("image/png", "image/svg+xml", "image/jpeg")
VALUE_CONTROLS = {"FloatSliderModel", "IntSliderModel", "FloatLogSliderModel", "CheckboxModel",
                  "ToggleButtonModel", "DropdownModel", "SelectModel", "RadioButtonsModel",
                  "ToggleButtonsModel", "SelectionSliderModel", "IntTextModel", "FloatTextModel",
                  "BoundedIntTextModel", "BoundedFloatTextModel"}
INDEX_CONTROLS = {"DropdownModel", "SelectModel", "RadioButtonsModel", "ToggleButtonsModel",
                  "SelectionSliderModel"}


@dataclass
class WidgetRun:
    """What driving one displayed widget did."""

    cell: int
    model: str
    control: str
    change: str
    new_images: int
    seconds: float
    actions: list = field(default_factory=list)


def _digest(data) -> str:
    if isinstance(data, (bytes, bytearray, memoryview)):
        return hashlib.sha256(bytes(data)).hexdigest()
    return hashlib.sha256(str(data).encode()).hexdigest()


class LiveKernel:
    """One kernel; ``execute`` runs code, ``models`` mirrors every widget model's state."""

    def __init__(self, cwd: Path, env: dict | None = None, startup_timeout: float = 120):
        from jupyter_client import KernelManager

        self.km = KernelManager(kernel_name="python3")
        self.km.start_kernel(cwd=str(cwd), env={**os.environ, **(env or {})})
        self.kc = self.km.client()
        self.kc.start_channels()
        self.kc.wait_for_ready(timeout=startup_timeout)
        self.models: dict[str, dict] = {}
        self.seen_images: set[str] = set()

    def close(self):
        self.kc.stop_channels()
        self.km.shutdown_kernel(now=True)

    # ------------------------------------------------------------------ messages
    def _track(self, msg):
        kind, content = msg["msg_type"], msg["content"]
        if kind == "comm_open":
            state = dict(content.get("data", {}).get("state", {}))
            self.models[content["comm_id"]] = state
        elif kind == "comm_msg":
            data = content.get("data", {})
            if data.get("method") in ("update", "echo_update"):
                self.models.setdefault(content["comm_id"], {}).update(data.get("state", {}))

    def _replies(self, msg_id: str, timeout: float) -> list[dict]:
        """Every iopub message whose parent is ``msg_id``, up to the kernel going idle."""
        out, deadline = [], time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no idle status within {timeout:.0f} s")
            try:
                msg = self.kc.get_iopub_msg(timeout=min(left, 5))
            except queue.Empty:
                continue
            self._track(msg)
            if msg["parent_header"].get("msg_id") != msg_id:
                continue
            out.append(msg)
            if msg["msg_type"] == "status" and msg["content"]["execution_state"] == "idle":
                return out

    def execute(self, code: str, timeout: float = 600) -> list[dict]:
        msg_id = self.kc.execute(code, store_history=True)
        msgs = self._replies(msg_id, timeout)
        errors = [m["content"] for m in msgs if m["msg_type"] == "error"]
        if errors:
            e = errors[0]
            raise RuntimeError(f"{e['ename']}: {e['evalue']}")
        self._count_images(msgs)
        return msgs

    def comm_send(self, comm_id: str, data: dict, timeout: float = 300) -> list[dict]:
        msg = self.kc.session.msg("comm_msg", {"comm_id": comm_id, "data": data})
        self.kc.shell_channel.send(msg)
        return self._replies(msg["header"]["msg_id"], timeout)

    def _count_images(self, msgs) -> int:
        """How many images in ``msgs`` were never shown before (and remember them)."""
        new = 0
        for m in msgs:
            blobs = []
            if m["msg_type"] in ("display_data", "execute_result", "update_display_data"):
                blobs = [m["content"]["data"][k] for k in IMAGE_MIMES if k in m["content"]["data"]]
            elif m["msg_type"] == "comm_msg":
                model = self.models.get(m["content"]["comm_id"], {})
                state = m["content"].get("data", {}).get("state", {})
                if model.get("_model_name") == "ImageModel" and "value" in state:
                    blobs = list(m.get("buffers") or []) or [state["value"]]
            for b in blobs:
                d = _digest(b)
                if d not in self.seen_images:
                    self.seen_images.add(d)
                    new += 1
        return new

    # ------------------------------------------------------------------ widgets
    @staticmethod
    def displayed_widgets(msgs) -> list[str]:
        return [m["content"]["data"][WIDGET_MIME]["model_id"] for m in msgs
                if m["msg_type"] in ("display_data", "execute_result") and WIDGET_MIME in m["content"]["data"]]

    def tree(self, model_id: str) -> list[str]:
        """The model and every model below it, depth first, in the order of ``children``."""
        order, stack = [], [model_id]
        while stack:
            mid = stack.pop(0)
            if mid in order or mid not in self.models:
                continue
            order.append(mid)
            kids = self.models[mid].get("children") or []
            stack = [k.removeprefix("IPY_MODEL_") for k in kids] + stack
        return order

    def interactive(self, model_id: str) -> bool:
        """Whether the widget holds a control, a button or an output (a progress bar holds none)."""
        kinds = {self.models[m].get("_model_name") for m in self.tree(model_id)}
        return bool(kinds & (VALUE_CONTROLS | {"ButtonModel", "OutputModel", "ImageModel"}))

    def _change(self, mid: str) -> tuple[dict, str]:
        s = self.models[mid]
        name = s["_model_name"]
        if name in INDEX_CONTROLS:
            labels = s.get("_options_labels") or []
            if len(labels) < 2:
                return {}, ""
            i = ((s.get("index") or 0) + 1) % len(labels)
            return {"index": i}, f"index -> {i} ({labels[i]})"
        if name in ("CheckboxModel", "ToggleButtonModel"):
            return {"value": not s["value"]}, f"value -> {not s['value']}"
        v, step = s["value"], s.get("step") or 1
        lo, hi = s.get("min", float("-inf")), s.get("max", float("inf"))
        new = v + step if v + step <= hi else v - step
        if not lo <= new <= hi:
            return {}, ""
        return {"value": new}, f"value {v} -> {new}"

    def drive(self, root: str, cell: int, timeout: float = 300) -> WidgetRun:
        """Change the widget's first control (then click its first button if that drew nothing)."""
        ids = self.tree(root)
        controls = [m for m in ids if self.models[m].get("_model_name") in VALUE_CONTROLS
                    and not self.models[m].get("disabled")]
        buttons = [m for m in ids if self.models[m].get("_model_name") == "ButtonModel"
                   and not self.models[m].get("disabled")]
        run = WidgetRun(cell, root, "", "", 0, 0.0)
        t0 = time.perf_counter()
        for mid in controls:
            state, text = self._change(mid)
            if not state:
                continue
            s = self.models[mid]
            run.control = f"{s['_model_name']} {s.get('description', '')!r}"
            run.change = text
            msgs = self.comm_send(mid, {"method": "update", "state": state, "buffer_paths": []}, timeout)
            self.models[mid].update(state)
            run.new_images += self._count_images(msgs)
            run.actions.append(text)
            break
        if run.new_images == 0 and buttons:
            s = self.models[buttons[0]]
            msgs = self.comm_send(buttons[0], {"method": "custom", "content": {"event": "click"}}, timeout)
            run.new_images += self._count_images(msgs)
            run.control = (run.control + " + " if run.control else "") + f"ButtonModel {s.get('description', '')!r}"
            run.actions.append("click")
        run.seconds = time.perf_counter() - t0
        return run


def widget_cells(nb) -> list[int]:
    """Indices of the code cells that mention a widget (build, show or drive one): the live run
    goes up to the last of them; which cells really display a widget is seen as they run."""
    return [i for i, c in enumerate(nb.cells) if c.cell_type == "code" and "widget" in c.source.lower()]


def drive_notebook(path: Path, env: dict | None = None, cell_timeout: float = 600) -> list[WidgetRun]:
    """Run ``path``'s code cells up to the last one that mentions a widget in a live kernel, then
    drive every widget they displayed; returns one :class:`WidgetRun` per widget."""
    import nbformat

    nb = nbformat.read(path, as_version=4)
    cells = widget_cells(nb)
    if not cells:
        return []
    kernel = LiveKernel(path.parent, env)
    shown = []
    try:
        for i, c in enumerate(nb.cells[: cells[-1] + 1]):
            if c.cell_type != "code":
                continue
            try:
                msgs = kernel.execute(c.source, cell_timeout)
            except RuntimeError as e:
                raise RuntimeError(f"{path.name} cell {i}: {e}") from None
            shown += [(i, mid) for mid in kernel.displayed_widgets(msgs) if kernel.interactive(mid)]
        # driven once the cells have run, so that no later cell sees the changed state
        runs = [kernel.drive(mid, i) for i, mid in shown]
    finally:
        kernel.close()
    return runs
