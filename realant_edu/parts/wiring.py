"""The robot's wiring as data, and a wiring diagram (SVG) drawn from that data.

The servo chains come from the contract: leg k (``robot.LEG_NAMES`` order) is one daisy
chain, board port -> hip servo -> ankle servo, with the IDs of ``robot.default_servo_id``.
The OpenCM9.04's four 3-pin ports are one shared bus, so which port a leg uses does not
matter electrically; the IDs do. We still give each leg its own port so cables stay tidy.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

from realant_edu import robot


@dataclass(frozen=True)
class Servo:
    joint: str  # e.g. "fl_hip"
    servo_id: int


@dataclass(frozen=True)
class Chain:
    """One leg's daisy chain: board port -> servos[0] (hip) -> servos[1] (ankle)."""

    port: int  # 1..4, a suggestion (all ports share the bus)
    leg: str
    servos: tuple[Servo, ...]


@dataclass(frozen=True)
class Link:
    src: str
    dst: str
    label: str


def servo_chains() -> tuple[Chain, ...]:
    """The four chains of a robot wired as documented (IDs from the contract)."""
    chains = []
    for k, leg in enumerate(robot.LEG_NAMES):
        servos = tuple(
            Servo(name, robot.default_servo_id(robot.joint_index(name)))
            for name in (f"{leg}_hip", f"{leg}_ankle")
        )
        chains.append(Chain(k + 1, leg, servos))
    return tuple(chains)


VOLTS = 12  # servo bus supply (AX-12A: 9-12 V, 12 V gives the contract's 1.5 N*m stall torque)

WIRED_LINKS: tuple[Link, ...] = (
    Link("pc", "board", "USB (micro-B): commands and telemetry"),
    Link("supply", "board", f"{VOLTS} V, 2-wire, to the board's power input"),
)
WIRELESS_LINKS: tuple[Link, ...] = (
    Link("lipo", "buck", "4S main lead, 14.8 V nominal (16.8 V full)"),
    Link("buck", "board", f"{VOLTS} V out: set with a meter BEFORE connecting"),
    Link("lipo", "buzzer", "balance lead: alarms on a low cell"),
    Link("hc06", "board", "TX to RX, RX to TX, 3.3 V, GND (4-pin serial port)"),
)

NODE_NAMES = {
    "pc": "Computer", "supply": f"{VOLTS} V lab supply", "board": "OpenCM9.04-A",
    "lipo": "LiPo 4S 3.3 Ah", "buck": "LM2596 buck", "buzzer": "Low-voltage buzzer", "hc06": "HC-06 Bluetooth",
}


def servo_table_markdown() -> str:
    """The servo ID table the assembly guide carries (a test checks the guide contains it)."""
    rows = ["| servo ID | joint | leg | board port |", "|---|---|---|---|"]
    for chain in servo_chains():
        for s in chain.servos:
            rows.append(f"| {s.servo_id} | `{s.joint}` | {chain.leg.upper()} | {chain.port} |")
    return "\n".join(rows)


# ---- drawing -----------------------------------------------------------------------------
W, H = 960, 860
BOX_W, BOX_H = 132, 46
# screen direction of each leg, top view with the robot's front (+x) pointing up the page
_SCREEN_DIR = {"fl": (-1, -1), "bl": (-1, 1), "br": (1, 1), "fr": (1, -1)}


def _box(x: float, y: float, title: str, sub: str = "", cls: str = "node", attrs: str = "") -> str:
    sub_text = f'<text x="{x}" y="{y + 15}" class="sub">{escape(sub)}</text>' if sub else ""
    return (
        f'<g class="{cls}"{attrs}><rect x="{x - BOX_W / 2}" y="{y - BOX_H / 2}" width="{BOX_W}" '
        f'height="{BOX_H}" rx="6"/><text x="{x}" y="{y - 2 if sub else y + 4}" class="title">{escape(title)}</text>{sub_text}</g>'
    )


def _line(x1: float, y1: float, x2: float, y2: float, label: str = "", cls: str = "wire") -> str:
    mid = ""
    if label:
        mid = f'<text x="{(x1 + x2) / 2}" y="{(y1 + y2) / 2 - 6}" class="label">{escape(label)}</text>'
    return f'<line x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}" class="{cls}"/>{mid}'


def _panel(x0: float, title: str, links: tuple[Link, ...], pos: dict[str, tuple[float, float]]) -> list[str]:
    """A power/data panel: nodes, numbered links, and a legend below that spells each link out."""
    out = [f'<text x="{x0}" y="505" class="panel">{escape(title)}</text>']
    for n, link in enumerate(links, start=1):
        (x1, y1), (x2, y2) = pos[link.src], pos[link.dst]
        out.append(_line(x1, y1, x2, y2, cls="power"))
        mx, my = (x1 + x2) / 2, (y1 + y2) / 2
        out.append(f'<circle cx="{mx}" cy="{my}" r="9" class="tag"/><text x="{mx}" y="{my + 4}" class="label">{n}</text>')
    for key, (x, y) in pos.items():
        out.append(_box(x, y, NODE_NAMES[key]))
    for n, link in enumerate(links, start=1):
        text = f"{n}: {NODE_NAMES[link.src]} -> {NODE_NAMES[link.dst]}: {link.label}"
        out.append(f'<text x="{x0 - 220}" y="{760 + 18 * n}" class="legend">{escape(text)}</text>')
    return out


def wiring_svg() -> str:
    """The wiring diagram as SVG text: servo chains (top) and the wired and wireless power builds."""
    cx, cy = W / 2, 250
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" '
        'font-family="sans-serif">',
        "<style>rect{fill:#fff;stroke:#333;stroke-width:1.5}.servo rect{fill:#e8f0ff}"
        ".board rect{fill:#e6f5e6}.wire{stroke:#1a4fd0;stroke-width:3}.power{stroke:#c03020;stroke-width:3}"
        "text{text-anchor:middle;font-size:12px}.title{font-weight:bold}.sub{font-size:11px;fill:#444}"
        ".label{font-size:10px;fill:#333}.legend{font-size:11px;text-anchor:start}.tag{fill:#fff;stroke:#c03020;stroke-width:2}"
        ".panel{font-size:15px;font-weight:bold}.head{font-size:18px;font-weight:bold}"
        "</style>",
        f'<text x="{cx}" y="28" class="head">RealAnt wiring (top view, front up): one daisy chain per leg, '
        f'Protocol 1.0 at {robot.SERVO_BUS_BAUD / 1e6:g} Mbps</text>',
    ]
    for chain in servo_chains():
        dx, dy = _SCREEN_DIR[chain.leg]
        port = (cx + dx * 70, cy + dy * 40)
        hip = (cx + dx * 230, cy + dy * 95)
        ankle = (cx + dx * 390, cy + dy * 150)
        parts.append(_line(*port, *hip, f"port {chain.port}"))
        parts.append(_line(*hip, *ankle, "3-pin"))
        for s, (x, y) in zip(chain.servos, (hip, ankle)):
            attrs = f' data-joint="{s.joint}" data-servo-id="{s.servo_id}"'
            parts.append(_box(x, y, f"ID {s.servo_id}", s.joint, cls="servo", attrs=attrs))
    parts.append(_box(cx, cy, "OpenCM9.04-A", "4 x 3-pin TTL ports", cls="board"))
    parts += _panel(240, "Wired build (the paper's setup)", WIRED_LINKS,
                    {"pc": (110, 570), "supply": (110, 700), "board": (370, 635)})
    parts += _panel(720, "Wireless build", WIRELESS_LINKS,
                    {"lipo": (580, 570), "buzzer": (580, 700), "buck": (850, 570), "board": (850, 700),
                     "hc06": (720, 635)})
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def write_wiring_svg(path: str | Path) -> Path:
    """Write the wiring diagram to ``path`` and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(wiring_svg())
    return path
