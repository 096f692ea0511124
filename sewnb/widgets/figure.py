"""What every widget controller shares (a matplotlib figure shown through an ``ipywidgets.Output``),
and an SVG sheet shown scaled to the page."""
from __future__ import annotations


class FigureView:
    """A controller with ``fig`` and ``output``: :meth:`_redraw` shows the figure in the output
    (replacing what it showed), or does nothing before the builder sets ``output``."""

    fig = None
    output = None

    def _redraw(self):
        if self.output is None:
            return
        from IPython.display import display

        with self.output:
            self.output.clear_output(wait=True)
            display(self.fig)


def svg_preview(svg_text: str, filename: str, width: int = 900):
    """An SVG shown scaled to the page (at most ``width`` px wide) with a link that saves the
    full-size file as ``filename``; an IPython ``HTML`` object."""
    import base64
    import html

    from IPython.display import HTML

    b64 = base64.b64encode(svg_text.encode("utf-8")).decode("ascii")
    uri = f"data:image/svg+xml;base64,{b64}"
    name = html.escape(filename)
    return HTML(f'<figure style="margin:0"><img src="{uri}" alt="{name}" '
                f'style="width:100%;max-width:{int(width)}px;height:auto;border:1px solid #ddd">'
                f'<figcaption>Scaled to the page; <a href="{uri}" download="{name}">save {name}</a> '
                f"to print it at 1:1 (one SVG unit is one centimetre).</figcaption></figure>")
