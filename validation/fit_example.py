"""One `wetclutch fit` end to end, as a section of the validation report: five engagements logged
by the offline ECU from hidden friction parameters (1 kHz, noise 1 N m / 0.2 K, 10 % of the rows
dropped and a 30 ms burst), the four friction parameters fitted with their 95 % intervals, the
paper's mu(T) law, and the figures (measured vs fitted torque with residuals, temperature, mu(v, T),
mu against temperature)."""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "host" / "src"))

from wetclutch.studies import fit, fitdemo  # noqa: E402

HIDDEN = {"friction.mu_static": 0.118, "friction.mu_kinetic": 0.142, "friction.v_stribeck_m_s": 0.9,
          "friction.k_per_C": 0.0015}
CONFIG = ROOT / "firmware_sim" / "config" / "default.ini"


def section(fig_dir: str | Path, results: list[fit.FitResult] | None = None) -> str:
    """The markdown section; the fit's result is appended to ``results`` when given (the report's
    checks)."""
    fig = Path(fig_dir)
    with tempfile.TemporaryDirectory() as tmp:
        engagements = fitdemo.series([40, 80, 120])
        logs = fitdemo.make_logs(CONFIG, HIDDEN, engagements, tmp, seed=3)
        res = fit.run_fit(logs, CONFIG, list(HIDDEN))
        if results is not None:
            results.append(res)
        law = fit.mu_vs_temperature(res)
        figs = fit.plot_fit(res, fig, prefix="fit_example", law=law)
    out = [
           "Five SAE No. 2-style engagements (3000 rpm, 0.4 kg m^2) run by `wetclutch-ecu --offline` from "
           "friction parameters hidden from the fit, logged at every 1 ms step with Gaussian noise "
           "(torque 1 N m, temperature 0.2 K), 10 % of the rows dropped at random and one 30 ms burst "
           "lost in each. `wetclutch fit` starts from firmware_sim/config/default.ini:", "",
           "| log | oil [C] | apply pressure [kPa] |", "|---|---|---|"]
    out += [f"| log{i:02d}.csv | {e.oil_C:g} | {e.pressure_kPa:g} |" for i, e in enumerate(engagements)]
    out += ["", "| parameter | hidden | start | estimate | 95 % interval | identifiable |", "|---|---|---|---|---|---|"]
    for e in res.estimates:
        out.append(f"| `{e.name}` | {HIDDEN[e.name]:g} | {e.start:.4g} | {e.value:.6g} | "
                   f"[{e.lo:.6g}, {e.hi:.6g}] | {'yes' if e.identifiable else 'NO'} |")
    out += ["", f"Residuals: torque rms {res.rms['torque']:.3f} N m over {res.n_samples['torque']} samples "
            f"(the 1 N m put in); {res.nfev} model evaluations, {res.elapsed_s:.1f} s.", "",
            "Friction against temperature (the paper's law mu(T) = mu0 (1 - k T)); the hidden law in that "
            f"form is mu0 = {HIDDEN['friction.mu_kinetic'] * (1 + 80 * HIDDEN['friction.k_per_C']):.5f}, "
            f"k = {HIDDEN['friction.k_per_C'] / (1 + 80 * HIDDEN['friction.k_per_C']):.6f} 1/degC:", "", "```",
            law.table_text(), "```", ""]
    out += [f"![{p.stem}](figures/{p.name})" for p in figs]
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    fig_dir = ROOT / "docs" / "figures"
    text = section(fig_dir)
    (ROOT / "docs" / "fit_example.md").write_text(text, encoding="utf-8")
    print(text)
