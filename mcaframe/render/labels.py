"""HTML-table labels for module, collapsed-group and group-interface nodes.

A module is drawn the way MCA2 drew it: controller vectors on the left, sensor vectors on the
right, inputs where their data arrives from. Commands come down into `ci` (top left) and leave
through `co` (bottom left); measurements come up into `si` (bottom right) and leave through `so`
(top right). HTML labels are not rotated by `rankdir`, so the picture stays upright in a
bottom-to-top layout.

Port names: `si`, `so`, `ci`, `co` for a whole vector, `so_3` for element 3 of `so`. Indices, not
element names, because names may contain dots and DOT ports must be plain identifiers.
"""

from __future__ import annotations

from html import escape

from mcaframe.render import style
from mcaframe.render.structure_view import ModuleInfo

TOP = ("ci", "so")  # left to right, as seen on the node
BOTTOM = ("co", "si")


def element_port(vector: str, index: int) -> str:
    return f"{vector}_{index}"


def module_label(
    info: ModuleInfo,
    *,
    ports: bool,
    inactive: bool,
    subtitle: str,
    collapsed: bool = False,
) -> str:
    """Label of a leaf module, or of a group drawn as one node (`collapsed`)."""
    border = "2" if collapsed else "1"
    line = style.INACTIVE_COLOR if inactive else "#444444"
    title_fill = style.COLLAPSED_FILL if collapsed else style.TITLE_FILL
    if inactive:
        title_fill = style.INACTIVE_FILL
    font = style.INACTIVE_COLOR if inactive else "#000000"
    title = f'<B>{escape(info.name)}</B><BR/><FONT POINT-SIZE="8">{escape(subtitle)}</FONT>'
    rows = [
        _vector_row(info, TOP, ports=ports, inactive=inactive),
        f'<TR><TD COLSPAN="2" BGCOLOR="{title_fill}"><FONT COLOR="{font}">{title}</FONT></TD></TR>',
        _vector_row(info, BOTTOM, ports=ports, inactive=inactive),
    ]
    return (
        f'<<TABLE BORDER="{border}" CELLBORDER="1" CELLSPACING="0" CELLPADDING="3" '
        f'COLOR="{line}">{"".join(rows)}</TABLE>>'
    )


def interface_label(info: ModuleInfo, side: str, *, ports: bool, inactive: bool) -> str:
    """The inside view of a drawn group's own vectors: `top` holds ci/so, `bottom` co/si."""
    vectors = TOP if side == "top" else BOTTOM
    line = style.INACTIVE_COLOR if inactive else "#666666"
    caption = (  # the cells say which vectors; the caption says whose (the group's own)
        f'<TR><TD COLSPAN="2" BORDER="0"><FONT POINT-SIZE="8"><I>{escape(info.name)}'
        "</I></FONT></TD></TR>"
    )
    body = _vector_row(info, vectors, ports=ports, inactive=inactive)
    rows = body + caption if side == "top" else caption + body
    return (
        f'<<TABLE BORDER="0" CELLBORDER="1" CELLSPACING="0" CELLPADDING="2" '
        f'COLOR="{line}" STYLE="dashed">{rows}</TABLE>>'
    )


def _vector_row(info: ModuleInfo, vectors: tuple[str, str], *, ports: bool, inactive: bool) -> str:
    cells = "".join(_vector_cell(info, v, ports=ports, inactive=inactive) for v in vectors)
    return f"<TR>{cells}</TR>"


def _vector_cell(info: ModuleInfo, vector: str, *, ports: bool, inactive: bool) -> str:
    names = info.vectors[vector]
    fill = style.EMPTY_FILL if not names or inactive else style.vector_fill(vector)
    font = style.INACTIVE_COLOR if inactive else style.vector_color(vector)
    head = f'<FONT COLOR="{font}"><B>{vector}</B></FONT>'
    if not names:
        return f'<TD PORT="{vector}" BGCOLOR="{fill}">{head} –</TD>'
    if ports:
        elements = "".join(
            f'<TD PORT="{element_port(vector, i)}" BGCOLOR="{fill}">{escape(n)}</TD>'
            for i, n in enumerate(names)
        )
        inner = (
            '<TABLE BORDER="0" CELLBORDER="1" CELLSPACING="0" CELLPADDING="2">'
            f'<TR><TD BGCOLOR="{fill}">{head}</TD>{elements}</TR></TABLE>'
        )
        return f'<TD PORT="{vector}" BORDER="0" CELLPADDING="0">{inner}</TD>'
    listed = names[: style.MAX_LISTED_ELEMENTS]
    text = "<BR/>".join(escape(n) for n in listed)
    if len(names) > len(listed):
        text += f"<BR/><I>… +{len(names) - len(listed)} more</I>"
    return (
        f'<TD PORT="{vector}" BGCOLOR="{fill}" BALIGN="LEFT">{head} ({len(names)})<BR/>'
        f'<FONT POINT-SIZE="8">{text}</FONT></TD>'
    )
