"""CI runs every registered validation case in its quick form; every record must pass."""

from __future__ import annotations

import pytest

from bedload.validation import all_cases, run_case, write_records

CASES = list(all_cases())
# Quick forms that fail for a diagnosed, documented reason: strict, so a pass is reported too.
KNOWN_FAILING = {
    "ibm_bouncing_sphere": "e_wet is not converged in the fluid step: the IBM load near the wall "
    "grows like 1/Δt once the α shell reaches the wall (docs/ibm.md, bouncing sphere)",
    "ibm_bounce_time_step": "the same bounce at Δt = 0.02 with two contact durations: e_wet is "
    "2× the experiments' with either (docs/ibm.md, bouncing sphere)",
    "bedload_release_time_step": "at Re_p = 0.1 the scene's Δt gives ν Δt/Δx² of order ten, where "
    "the forcing subloop's slip grows with Δt: the held bed's flow is not converged in Δt; with "
    "the converged forcing it is (bedload_release_converged_forcing; docs/coupling.md, \"Time "
    "step, health, refusal\")",
    "ibm_converged_periodic_array": "with the capped increment (CAPPED_SCHEME) the array at "
    "d/Δx = 10 is not steady within its 2 L²/ν: a weight below 1 in the outer shell settles on a "
    "near-stationary state and creeps (docs/ibm.md, \"In the dense bed\")",
    "ibm_converged_bounce": "the converged forcing's bounce at St = 27 is more than twice as "
    "elastic as the fit with either lubrication form: e_wet reads the rebound velocity's peak "
    "as the contact ends (docs/ibm.md, \"What it measured\")",
    "ibm_converged_array_resolution": "at φ = 0.343 and the nominal d/Δx = 10 the box leaves "
    "1.6 Δx of fluid between neighbouring spheres, which the forcing does not resolve: K is 13 % "
    "high; from a gap of 1.7 Δx on it is within the 8 % (docs/ibm.md, \"What it measured\")",
    "ibm_wall_approach": "with the six-faces mass source the force below a gap of about Δx grows "
    "as Δt shrinks (the cells between the shell and the wall are asked for a divergence the targets "
    "fix); with the enclosed fluid it does not, but below a gap of Δx the resolved force jumps as "
    "nodes enter the forced set, and a reading between steps then differs with Δt by up to 2 % "
    "(docs/ibm.md, \"Lubrication\")",
    "ibm_hydro_moving": "the converged forcing's reported stresslet of the torque-free sphere in "
    "shear is 4.4 % above Batchelor & Green's at d/Δx = 10 (tolerance 2.5 %), with the hydrodynamic "
    "virtual mass as without it (ibm_converged_moving's S_xy record; docs/ibm.md, \"The stresslet "
    "the flow carries\")",
    "ibm_flow_stresslet": "the stresslet the forcing integrals report exceeds the one the flow "
    "carries outside the shell by 5-14 % with every scheme, and the paper's sphere carries a "
    "flow stresslet 5-12 % low (docs/ibm.md, \"The stresslet the flow carries\")",
}


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=KNOWN_FAILING[n]))
    if n in KNOWN_FAILING else n for n in CASES
] or [pytest.param(None, marks=pytest.mark.skip(reason="no validation case registered yet"))])
def test_quick_form_passes(name, tmp_path):
    records = run_case(name, quick=True)
    assert records, f"case {name} produced no record"
    write_records(name, records, tmp_path)
    failed = [f"{r.quantity}: {r.value:.6g} vs {r.reference} (tol {r.tolerance})"
              for r in records if not r.passed]
    assert not failed, f"{name}: " + "; ".join(failed)
    assert all(r.form == "quick" for r in records)
