"""ExampleGain, the template a new FMU copies (crates/example-gain,
fmu/example-gain, one row of build-fmu's registry): build-fmu builds and
packages it for this machine in both FMI versions, FMPy validates it, and
FMPy's runs give y = k u in Co-Simulation and Model Exchange."""

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu


@pytest.fixture(scope="module")
def examples(fmu):
    return fmu.parent / "examples"


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_fmpy_validates_and_runs_the_example(examples, version):
    path = examples / ("ExampleGain.fmu" if version == "2.0" else "fmi3/ExampleGain.fmu")
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.fmiVersion == version
    assert [v.name for v in md.modelVariables if v.causality != "independent"] == ["u", "k", "y"]
    t = np.linspace(0.0, 1.0, 11)
    signal = np.array(list(zip(t, np.sin(3.0 * t))), dtype=[("time", float), ("u", float)])
    for fmi_type in ["CoSimulation", "ModelExchange"]:
        result = simulate_fmu(str(path), fmi_type=fmi_type, input=signal, start_values={"k": -1.5},
                              output=["u", "y"], output_interval=0.1, stop_time=1.0)
        assert len(result) >= 10, fmi_type
        # y is the gain times the input the FMU was given at that time.
        assert np.allclose(result["y"], -1.5 * result["u"], rtol=0, atol=1e-12), fmi_type
        assert np.ptp(result["u"]) > 0.5, fmi_type


def test_the_example_is_not_shipped(fmu):
    """Built for this machine only, beside the shipped FMUs, not among them."""
    assert not (fmu.parent / "ExampleGain.fmu").exists()
