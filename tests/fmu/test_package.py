"""The archive and its modelDescription.xml, as fmpy and the standard see them."""

import shutil
import subprocess
import zipfile

import pytest
from fmpy.validation import validate_fmu

EXPORTED = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
    "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}


def test_fmpy_validation_reports_no_problems(fmu_path):
    assert validate_fmu(fmu_path) == []


def test_archive_holds_description_binary_and_documentation(fmu_path, md):
    with zipfile.ZipFile(fmu_path) as z:
        names = sorted(z.namelist())
        html = z.read("documentation/index.html").decode()
    assert names == ["binaries/linux64/WalkCycle.so", "documentation/index.html", "modelDescription.xml"]
    for v in md.modelVariables:
        assert f"<code>{v.name}</code>" in html, v.name
    assert md.guid in html


def test_binary_exports_exactly_the_fmi2_functions_beside_fmi3_and_the_c_abi(unzipdir):
    if shutil.which("nm") is None:
        pytest.skip("nm is not installed")
    out = subprocess.run(
        ["nm", "-D", "--defined-only", f"{unzipdir}/binaries/linux64/WalkCycle.so"],
        check=True, capture_output=True, text=True,
    ).stdout
    names = {line.split()[2] for line in out.splitlines() if len(line.split()) == 3}
    assert {n for n in names if n.startswith("fmi2")} == EXPORTED
    # The same library carries the FMI 3.0 export (tests/fmu/test_fmi3.py) and the C ABI.
    assert all(n.startswith(("fmi2", "fmi3", "wc_")) for n in names), sorted(names - EXPORTED)


def test_description_declares_capabilities_units_and_structure(md):
    cs = md.coSimulation
    assert cs.modelIdentifier == "WalkCycle"
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.canInterpolateInputs and not cs.providesDirectionalDerivative
    units = {u.name: u for u in md.unitDefinitions}
    assert {"rad", "rad/s", "m", "kg", "J", "N.m", "N.m.s", "s"} <= set(units)
    assert [d.name for d in units["rad"].displayUnits] == ["deg"]
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["theta"].displayUnit == "deg" and by_name["theta0"].displayUnit == "deg"
    assert by_name["tau_knee"].causality == "input" and by_name["tau_knee"].unit == "N.m"
    assert by_name["impact_law"].type == "Enumeration"
    assert [i.name for i in by_name["impact_law"].declaredType.items] == ["physical", "thesis"]
    for n in ["phase", "stance_leg", "step_count", "event_count"]:
        assert by_name[n].type == "Integer" and by_name[n].causality == "output"
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    assert [u.variable for u in md.initialUnknowns] == outputs
    assert md.defaultExperiment.stepSize == "0.001"
    assert {c.name for c in md.logCategories} >= {"logEvents", "logStatusError", "logAll"}
