"""The paper's compactness analysis (§III-A, Fig. 3): at equal hovering efficiency η_h and mass, how the
circumscribed area S_c(n) of n rotors grows with n; and FLOAT, a quadrotor and a hexarotor of FLOAT's
mass with the same 6-inch rotors (the curtain scene's comparison vehicles) placed on it.

Each vehicle's η_h is the paper's m / ΣP_ideal with its real hover thrusts: FLOAT's coaxial pair pays
the coaxial induced-power factor κ_int, the hexarotor its cant (thrusts from its allocation). Its area
is the real one: FLOAT's hull circle, the rotors' tips of the others (R = arm + r).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from floatgs.airframe.params import load_airframe
from floatgs.airframe.power import (
    circumscribed_area_m2,
    circumscribed_radius_ratio,
    coaxial_power_w,
    hover_efficiency_kg_w,
    ideal_rotor_power_w,
    rotor_power_w,
)
from floatgs.airframe.wake import hexarotor_thrusts
from floatgs.constants import GRAVITY_M_S2
from floatgs.scene import load_scene


@dataclass(frozen=True)
class CompactnessConfig:
    max_rotors: int = 8
    out_dir: str | None = None

    def __post_init__(self) -> None:
        if self.max_rotors < 6:
            raise ValueError(f"max_rotors: must be at least 6 (the hexarotor is marked), got {self.max_rotors}")


def vehicle_figures() -> dict[str, dict[str, float]]:
    """η_h (kg/W, ideal power), electrical hover power (W) and circumscribed area (m²) per vehicle."""
    af = load_airframe()
    r, rho, m, pw = af.rotors.radius_m, af.rotors.air_density_kg_m3, af.mass_kg, af.power
    c = load_scene("curtain").params
    hover = m * GRAVITY_M_S2
    quad_f = np.full(4, hover / 4.0)
    hex_f, _ = hexarotor_thrusts(m, (0.0, 0.0, 0.0), c.hex_arm_m, math.radians(c.hex_cant_deg), af.rotors.km_over_kf_m)

    def isolated(f: np.ndarray) -> tuple[float, float]:
        ideal = float(np.sum(ideal_rotor_power_w(f, r, rho)))
        elec = float(np.sum(rotor_power_w(f, r, rho, pw.figure_of_merit, pw.drive_efficiency)))
        return ideal, elec

    coax_ideal = pw.coaxial_factor * 2.0 * float(ideal_rotor_power_w(hover / 2.0, r, rho))
    out = {"float": {"n_rotors": 2.0, "eta_h_kg_w": m / coax_ideal,
                     "hover_power_w": float(coaxial_power_w(hover / 2.0, hover / 2.0, r, rho, pw)),
                     "area_m2": math.pi * (0.5 * af.body.hull_diameter_m) ** 2}}
    for name, f, reach in (("quad", quad_f, c.quad_arm_m + r), ("hex", hex_f, c.hex_arm_m + r)):
        ideal, elec = isolated(f)
        out[name] = {"n_rotors": float(len(f)), "eta_h_kg_w": m / ideal, "hover_power_w": elec,
                     "area_m2": math.pi * reach**2}
    return out


def run_compactness(config: CompactnessConfig = CompactnessConfig()) -> dict[str, Any]:
    """S_c(n) / S_c(1) at equal η_h, the diameter ratios, and the three vehicles' figures."""
    af = load_airframe()
    m, rho = af.mass_kg, af.rotors.air_density_kg_m3
    eta_ref = hover_efficiency_kg_w(m, af.rotors.radius_m, 1, rho)
    base = circumscribed_area_m2(eta_ref, m, 1, rho)
    result: dict[str, Any] = {"mass_kg": m, "eta_h_single_6in_kg_w": eta_ref}
    for n in range(1, config.max_rotors + 1):
        result[f"area_ratio_n{n}"] = circumscribed_area_m2(eta_ref, m, n, rho) / base
        result[f"diameter_ratio_n{n}"] = circumscribed_radius_ratio(n) / math.sqrt(n)
    vehicles = vehicle_figures()
    for name, fig in vehicles.items():
        result[f"eta_h_{name}_kg_w"] = fig["eta_h_kg_w"]
        result[f"hover_power_{name}_w"] = fig["hover_power_w"]
        result[f"area_{name}_m2"] = fig["area_m2"]
    pw = af.power
    pack_wh = pw.cells * 0.5 * (pw.cell_full_v + pw.cell_empty_v) * pw.capacity_mah / 1000.0
    result["hover_endurance_float_min"] = 60.0 * pack_wh / (vehicles["float"]["hover_power_w"] + pw.avionics_w)
    if config.out_dir:
        out = Path(config.out_dir)
        out.mkdir(parents=True, exist_ok=True)
        result["png"] = str(plot_compactness(result, vehicles, config.max_rotors, out / "compactness.png"))
    return result


def plot_compactness(result: dict[str, Any], vehicles: dict[str, dict[str, float]], max_rotors: int,
                     path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))
    ns = np.arange(1, max_rotors + 1)
    ratios = [result[f"area_ratio_n{n}"] for n in ns]
    bars = ax1.bar(ns, ratios, color="#9ecae1", edgecolor="k", lw=0.6)
    for b, n in zip(bars, ns, strict=True):
        ax1.text(b.get_x() + b.get_width() / 2, b.get_height() + 0.1, f"D×{result[f'diameter_ratio_n{n}']:.2f}",
                 ha="center", fontsize=8)
    ax1.set_xlabel("number of rotors n")
    ax1.set_ylabel("S_c(n) / S_c(1)")
    ax1.set_title("circumscribed area at equal η_h and mass (paper eq. S_c(n))")
    m, rho = result["mass_kg"], load_airframe().rotors.air_density_kg_m3
    eta = np.linspace(0.004, 0.022, 100)
    colors = {"float": "#1f77b4", "quad": "#ff7f0e", "hex": "#2ca02c"}
    for rotors, style in ((1, "-"), (4, "--"), (6, ":")):
        ax2.plot(eta * 1000, [circumscribed_area_m2(e, m, rotors, rho) for e in eta], "k", ls=style, lw=0.8,
                 label=f"S_c(η_h), n = {rotors}")
    for name, f in vehicles.items():
        ax2.scatter(1000 * f["eta_h_kg_w"], f["area_m2"], s=60, color=colors[name], zorder=3,
                    label=f"{name}: η_h {1000 * f['eta_h_kg_w']:.1f} g/W, {f['hover_power_w']:.0f} W")
    ax2.set_xlabel("hovering efficiency η_h [g/W of ideal power]")
    ax2.set_ylabel("circumscribed area [m²]")
    ax2.set_title(f"vehicles of {m:.3f} kg with 6-inch rotors")
    ax2.legend(fontsize=8)
    ax2.set_ylim(0, 0.25)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
