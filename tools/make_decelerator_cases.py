"""Writes cases/decelerator/*.yaml from [decelerator-FE] Tables 1-3 and the
stated rules for the geometry the seed leaves out. Run once; the YAML files
are the articles (they carry every number with its source or assumption).

    python tools/make_decelerator_cases.py
"""
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parents[1] / "cases" / "decelerator"
SLUG_FT2 = 14.593902937 * 0.3048 ** 2      # kg m^2
LB = 0.45359237
IN = 0.0254
STEEL = 7850.0                              # kg/m^3

ARTICLES = {  # Table 1: weight lb, axial c.g. in from base, roll, pitch inertia slug ft^2
    31: (31.4, 3.27, 0.0461, 0.0482, "Table 1, first row (31.4-lb article)"),
    20: (20.1, 3.31, 0.0374, 0.0400, "Table 1, second row (20.1-lb article)"),
}
TESTS = {  # Table 2: sublet lb, chord in, span in, tip wt lb, tip c.g. %c
    "1": (20, 4.75, 19.1, 0.238, 35.0), "3": (20, 4.75, 13.2, 0.354, 38.4), "4": (31, 7.20, 21.1, 0.282, 35.6),
    "5": (31, 4.75, 21.0, 0.155, 34.5), "6": (31, 7.20, 16.5, 0.282, 35.6), "8": (31, 4.75, 18.3, 0.315, 37.4),
    "9": (31, 7.20, 13.0, 0.282, 35.6),
}
# the structural options of every case: the model's defaults, written out (the seed's own discretisation is
# fabric.membrane: cord_net with fabric.weights: seed)
OPTIONS = {"section.table": "tn3361", "cp_law": "tn3361", "fabric.membrane": "cord_net",
           "fabric.weights": "tributary", "tip_mass.inertia": "linear_density"}
# [decelerator-FE] says the edges are hemmed and gives no width
HEM = ("0.375 in", "[decelerator-FE] Formulations: the leading and trailing edges are hemmed; the width is not "
       "given: a 3/8-in single-fold hem, about what the seed's equal weights add to the edges at its 5 chord "
       "nodes (0.075 c: 0.36-0.54 in); range: a cut or sealed edge to a 3/4-in hem", ("0 in", "0.75 in"))
# test 3b has no equilibrium the solver reaches (docs/decelerator.md): the chain stops after this
TIME_BUDGET = ("2 min", "test 3b is known not to converge (docs/decelerator.md, tests 3b and 1a); its whole "
               "solve chain took 96 s on a loaded two-core machine (measured) and a quarter of an hour on a "
               "slower one (issue 12): two minutes bound the search, after which the chain reports what each "
               "method reached")
TABLE3 = {  # spin Hz calc/meas, sink ft/s calc/meas, cone deg calc/meas
    "5": (11.09, 19.0, 121.7, 100.0, 12.1, 24), "8": (9.18, 9.36, 129.3, 116.0, 19.4, 27),
    "4": (9.37, 9.07, 98.3, 95.4, 20.1, 28), "6": (12.38, 10.8, 105.8, 105.0, 25.2, 30),
    "9": (16.68, 10.1, 114.7, 114.0, 28.2, 24), "1": (8.79, 15.3, 98.5, 77.0, 19.3, 31),
    "1a": (15.4, 15.3, 88.6, 77.0, 30.8, 31), "3": (8.64, 20.7, 114.8, 91.4, 21.4, 45),
    "3b": (20.7, 20.7, 103.9, 91.4, 34.8, 45),
}


def eta_jorgensen(ld):
    """AeroSandbox's fit of Jorgensen's eta (models/data/jorgensen_eta_vs_fineness.csv header)."""
    return 1 - 23.00906 / (ld + 122.76900) - (13.00645 / (ld + 24.36756)) ** 2


def centerbody(weight_lb, roll, pitch, cg_in=None):
    m = weight_lb * LB
    Ir, Ip = roll * SLUG_FT2, pitch * SLUG_FT2
    d = np.sqrt(8 * Ir / m)
    L = np.sqrt(12 * (Ip / m - d ** 2 / 16))
    cg = L / 2 if cg_in is None else cg_in * IN
    return m, d, L, cg


def block(name, value, prov, kind="source", width=34, rng=None):
    extra = f", range: [{rng[0]}, {rng[1]}]" if rng else ""
    return f"  {name + ':':{width}} {{value: {value}, {kind}: \"{prov}\"{extra}}}"


def rel(value, unit, lo, hi, fmt=".3f"):
    """A plausible range around an assumed value, as factors of it."""
    return (f"{value * lo:{fmt}} {unit}".strip(), f"{value * hi:{fmt}} {unit}".strip())


def hoerner_ca0(ld):
    # Hoerner, Fluid-Dynamic Drag (1965) ch. 3, flat-faced cylinder in axial flow (as recalled in a literature search)
    tab = np.array([[0.0, 1.17], [0.5, 1.15], [1.0, 0.90], [2.0, 0.85], [4.0, 0.87], [8.0, 0.99]])
    return float(np.interp(ld, tab[:, 0], tab[:, 1]))


def write_case(fname, title, header, cb, wing, tip, fabric, mesh, reference, guess=None, score=None,
               time_budget=None):
    m, d, L, cg, cbsrc, cgsrc, inertia = cb
    ld = L / d
    chord, span, tipwt, tipcg, wsrc = wing
    a_rod = np.sqrt(tipwt * LB / (STEEL * np.pi * chord * IN))
    lines = [f"# {header}", "model: decelerator", f"title: {title}", "options:"] + \
        [f"  {k}: {v}" for k, v in OPTIONS.items()] + ["parameters:", "  centerbody:"]
    pad = lambda s: "  " + s  # noqa: E731
    lines += [pad(block("weight", f"{m / LB:g} lb", cbsrc)),
              pad(block("roll_inertia", f"{inertia[0]:g} slug*ft**2", cbsrc)),
              pad(block("pitch_inertia", f"{inertia[1]:g} slug*ft**2", cbsrc)),
              pad(block("pitch_inertia_error", "0",
                        "Table 1 as given; range: a pendulum measurement of a moment of inertia is good to about "
                        "1 % (Table 1's three digits alone: +-0.1 %), and the coning moment depends on the "
                        "pitch-roll difference, a few per cent of the pitch inertia", "assumed", rng=("-0.01", "0.01"))),
              pad(block("cg_height", f"{cg / IN:.3f} in", cgsrc, "source" if "Table" in cgsrc else "assumed",
                        rng=None if "Table" in cgsrc else rel(cg / IN, "in", 0.9, 1.1))),
              pad(block("diameter", f"{d / IN:.3f} in",
                        f"uniform solid cylinder with the mass and both inertias of {cbsrc}: d = sqrt(8 I_roll/m); "
                        "a real, non-uniform body: +-10 %", "assumed", rng=rel(d / IN, "in", 0.9, 1.1))),
              pad(block("length", f"{L / IN:.3f} in",
                        f"uniform solid cylinder with the mass and both inertias of {cbsrc}: "
                        "L = sqrt(12 (I_pitch/m - d^2/16)); a real, non-uniform body: +-10 %", "assumed",
                        rng=rel(L / IN, "in", 0.9, 1.1))),
              pad(block("axial_force_coefficient", f"{hoerner_ca0(ld):.3f}",
                        f"flat-faced cylinder in axial flow at L/d = {ld:.2f}, Hoerner 'Fluid-Dynamic Drag' (1965) "
                        "ch. 3 values interpolated (recalled, not checked against the book); base area; range: from "
                        "L/d = 2 (0.85) to a disk (1.17)", "assumed", rng=("0.80", "1.17"))),
              pad(block("crossflow_drag_coefficient", "1.2",
                        "subcritical 2-D cross-flow drag of a circular cylinder, Jorgensen NASA TR R-474 (1977); "
                        "range: near the drag crisis it falls toward 0.8", "assumed", rng=("0.8", "1.2"))),
              pad(block("crossflow_factor", f"{eta_jorgensen(ld):.3f}",
                        f"Jorgensen eta at L/d = {ld:.2f} from the AeroSandbox fit in models/data/"
                        "jorgensen_eta_vs_fineness.csv (extrapolated below L/d = 1.46)", "assumed",
                        rng=("0.45", "0.65")))]
    lines += ["  wing:",
              pad(block("chord", f"{chord} in", wsrc)), pad(block("span", f"{span} in", wsrc)),
              pad(block("attachment_radius", f"{d / 2 / IN:.3f} in",
                        "wing root on the upper rim: y_w = d/2; range: a fitting's offset either way", "assumed",
                        rng=rel(d / 2 / IN, "in", 0.87, 1.14))),
              pad(block("attachment_height", f"{(L - cg) / IN:.3f} in",
                        "wing root on the upper face: z_w = L - c.g. height; range: the face or somewhat below it "
                        "on the side", "assumed", rng=rel((L - cg) / IN, "in", 0.85, 1.06)))]
    lines += ["  fabric:", pad(block("areal_mass", fabric[0], fabric[1])),
              pad(block("modulus", "2e6 lbf/ft", "[decelerator-FE] Results of Computations: 'estimated to be 2e6 lb/ft'")),
              pad(block("slack_strain_width", "1e-7",
                        "smoothing of the tension-only switch, well below the 1e-5..1e-4 equilibrium strains; "
                        "tests show the result does not depend on it", "assumed", rng=("3e-8", "3e-7"))),
              pad(block("hem_width", HEM[0], HEM[1], "assumed", rng=HEM[2])),
              pad(block("poisson_ratio", "0.3", "fabric.membrane: tension_field; the seed gives none: a typical "
                        "value for polymer films and woven fabrics under biaxial tension; range: loosely woven "
                        "cloth to a polyethylene film", "assumed", rng=("0.1", "0.45"))),
              pad(block("shear_modulus_ratio", "1e-4", "fabric.membrane: woven; the seed's cord net has no shear "
                        "stiffness and the seed gives none: the initial in-plane shear rigidity of woven fabrics "
                        "is 1e-5..1e-3 of their tensile stiffness (Kawabata-type measurements, recalled, not "
                        "checked); range: none to ten times that", "assumed", rng=("0", "1e-3"))),
              pad(block("compressive_stiffness_ratio", "1e-6", "the residual stiffness of a slack cord or a wrinkled "
                        "or slack membrane (Zhang & Kiendl 2024 keep such a reduction factor); far below the "
                        "ratio of taut strain (1e-4) to the chord lines' contraction (up to 0.1), so that it "
                        "carries no load (1e-4 moves test 6's cone by 2 deg); a test shows 0..1e-5 moves spin and sink by "
                        "under 0.3 % and the cone by under 0.3 deg", "assumed", rng=("0", "1e-5")))]
    lines += ["  tip_mass:", pad(block("weight", f"{tipwt} lb", wsrc)),
              pad(block("cg_chord_fraction", f"{tipcg} percent", tip.removeprefix("assumed: "),
                        "assumed" if tip.startswith("assumed: ") else "source",
                        rng=("30 percent", "40 percent") if tip.startswith("assumed: ") else None)),
              pad(block("rod_radius", f"{a_rod * 1000:.3f} mm",
                        "solid steel rod (7850 kg/m^3) as long as the tip chord, radius from its weight; range: "
                        "brass to a hollow or aluminium rod", "assumed", rng=rel(a_rod * 1000, "mm", 0.85, 1.3))),
              pad(block("crossflow_drag_coefficient", "0",
                        "the seed gives the tip rod no aerodynamic load; 1.2 (a circular cylinder in "
                        "subcritical cross-flow) adds its drag", "assumed", rng=("0", "1.2")))]
    lines += ["  inflow:",
              pad(block("thrust_fraction", "0.9", "[decelerator-FE] Force and Moment Evaluations: 0.9 x total weight")),
              pad(block("interference_exponent", "1.7", "[decelerator-FE] w_CB/V_s = (R/r)^1.7 (its Ref. 10)")),
              pad(block("interference_limit", "1.8", "[decelerator-FE] held at its r/R = 1.8 value inboard"))]
    lines += [block("air_density", "1.225 kg/m^3", "ISA sea level; the tests' altitude is not given; range: "
                    "sea level to about 6500 ft, or a cold day", "assumed", rng=("1.00 kg/m^3", "1.25 kg/m^3")),
              block("gravity", "9.80665 m/s^2", "standard gravity; range: equator to pole", "assumed",
                    rng=("9.780 m/s^2", "9.832 m/s^2"))]
    lines += ["  mesh:", pad(block("strips", mesh[0], mesh[2])), pad(block("chord_nodes", mesh[1], mesh[2]))]
    if guess:
        lines += ["initial_guess:"] + [block(k, v, gsrc) for k, v, gsrc in guess]
    lines += ["numerics:", "  method: auto", "  tolerance: {value: 1e-9, assumed: \"forces to 1e-9 of the weight: "
              "the cords' stiffness (1e6 lbf/ft) times round-off in the node positions sets the floor\"}"]
    if time_budget:
        lines += [f"  time_budget: {{value: {time_budget[0]}, assumed: \"{time_budget[1]}\"}}"]
    if score is not None:
        lines += [f"# {score}", "score: false"]
    if reference:
        lines += ["reference:"] + reference
    (OUT / fname).write_text("\n".join(lines) + "\n")


def table3_reference(test):
    sc, sm, vc, vm, cc, cm = TABLE3[test]
    src = f"[decelerator-FE] Table 3, test {test}"
    return [
        "  calculated:", f"    source: \"{src}, calculated\"",
        "    values: {" + f"spin_rate_hz: {sc}, sink_rate_ft_s: {vc}, cone_angle_deg: {cc}" + "}",
        "  measured:", f"    source: \"{src}, measured (Ref. 4 drop tests)\"",
        "    values: {" + f"spin_rate_hz: {sm}, sink_rate_ft_s: {vm}, cone_angle_deg: {cm}" + "}",
    ]


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    fabric = ("0.05 lb/ft^2", "[decelerator-FE] Results of Computations: polyethylene 'approximately 0.05 lb/ft^2'")
    mesh = (10, 5, "[decelerator-FE] Results of Computations: five spanwise by 10 chordwise, 50 nodal masses")
    for test, (sub, chord, span, tipwt, tipcg) in TESTS.items():
        w, cgi, roll, pitch, src = ARTICLES[sub]
        m, d, L, cg = centerbody(w, roll, pitch, cgi)
        cb = (m, d, L, cg, f"[decelerator-FE] {src}", f"[decelerator-FE] {src}, axial c.g. from base", (roll, pitch))
        variants = [(test, tipcg, f"[decelerator-FE] Table 2, test {test}")]
        if test == "1":
            variants.append(("1a", 27.2, "[decelerator-FE] Table 3 note a: tip c.g. at 27.2 % chord"))
        if test == "3":
            variants.append(("3b", 28.2, "[decelerator-FE] Table 3 note b: tip c.g. at 28.2 % chord"))
        for name, cgp, cgsrc in variants:
            wing = (chord, span, tipwt, cgp, f"[decelerator-FE] Table 2, test {test}")
            shifted = name != test
            write_case(f"test{name}.yaml", f"Ref. 4 drop-test article, test {name} ([decelerator-FE] Tables 1-3)",
                       f"Samara-wing decelerator, Ref. 4 drop test {name}, as analysed in [decelerator-FE].",
                       cb, wing, cgsrc, fabric, mesh, table3_reference(name),
                       score=(f"the seed's tip c.g. shifted to match test {test}'s measurements: not an independent "
                              "article, not scored") if shifted else None,
                       time_budget=TIME_BUDGET if name == "3b" else None)
    # test 6 from the seed's own start (Method of Solution)
    w, cgi, roll, pitch, src = ARTICLES[31]
    m, d, L, cg = centerbody(w, roll, pitch, cgi)
    cb = (m, d, L, cg, f"[decelerator-FE] {src}", f"[decelerator-FE] {src}, axial c.g. from base", (roll, pitch))
    ssrc = "[decelerator-FE] Method of Solution: start values for test 6"
    guess = [("omega_x1", "4.68 rad/s", ssrc), ("omega_y1", "-28.5 rad/s", ssrc), ("omega_z1", "63.0 rad/s", ssrc),
             ("sink_rate", "103 ft/s", ssrc), ("tip_flap", "33.3 deg", ssrc + " (initial tip flap)"),
             ("tip_twist", "2.35 deg", ssrc + " (initial tip twist)")]
    fsrc = "[decelerator-FE] Method of Solution: final values for test 6"
    ref = table3_reference("6") + [
        "  iteration:", f"    source: \"{fsrc}\"",
        "    values: {omega_x1_rad_s: 5.85, omega_y1_rad_s: -32.6, omega_z1_rad_s: 70.4, sink_rate_ft_s: 106, "
        "tip_flap_angle_deg: 32.8, tip_twist_angle_deg: 1.03}"]
    chord, span, tipwt, tipcg = TESTS["6"][1:]
    write_case("test6_seed_start.yaml", "Ref. 4 test 6 from the seed's own start ([decelerator-FE] Method of Solution)",
               "Samara-wing decelerator, Ref. 4 drop test 6, started from the values the seed quotes.",
               cb, (chord, span, tipwt, tipcg, "[decelerator-FE] Table 2, test 6"),
               "[decelerator-FE] Table 2, test 6", fabric, mesh, ref, guess,
               score="test 6 again, from the seed's start values: scored as test6")
    # Ref. 1 wind-tunnel articles
    m, d, L, cg = centerbody(4.0, 0.00334, 0.00395, None)
    src = "[decelerator-FE] Results of Computations: Ref. 1 articles"
    cb = (m, d, L, cg, src, "uniform solid cylinder: c.g. at mid-length (the text gives none)", (0.00334, 0.00395))
    write_case("ref1_wind_tunnel.yaml", "Ref. 1 wind-tunnel article, 4.0 lb ([decelerator-FE] Figs. 8-10)",
               "Samara-wing decelerator, Ref. 1 subscale wind-tunnel article; the tip c.g. is the swept parameter.",
               cb, (3, 5, 0.1, 35.0, src),
               "assumed: the one tip c.g. the text names for Figs. 8-10 (its 35 % point); the figures' other values "
               "are not in the text; sweep it with --set; range: the tip c.g.s of Table 2 widened to 30-40 %",
               ("0.2 lb/ft^2", src + ": Kevlar 'weighing 0.2 lb/ft^2'"),
               (6, 5, src + ": six chordwise elements, five spanwise"), None)

if __name__ == "__main__":
    main()
