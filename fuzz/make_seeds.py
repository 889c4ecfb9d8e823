"""Writes fuzz/seeds/fmu_state/: serialized FMU states of the five models as
an importer gets them (FMPy over target/fmu's FMUs, FMI 2.0 and 3.0, each
interface the model has, after initialization and after a step), each
behind the first byte that makes the fmu_state target pick its model,
version and interface (fuzz/src/lib.rs's `pick`). Run after
`cargo run --release -p build-fmu`: python3 fuzz/make_seeds.py"""

import pathlib

import fmpy
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3Slave

ROOT = pathlib.Path(__file__).resolve().parent.parent
MODELS = ["TransfemoralKnee", "TransfemoralLeg", "TransfemoralFreeLeg", "KneeController", "GaitPlayback"]
OUT = ROOT / "fuzz" / "seeds" / "fmu_state"


def states(path, version, interface):
    md = read_model_description(str(path))
    unzipped = fmpy.extract(str(path))
    kinds = {(2, "CS"): FMU2Slave, (2, "ME"): FMU2Model, (3, "CS"): FMU3Slave, (3, "ME"): FMU3Model}
    identifier = (md.coSimulation if interface == "CS" else md.modelExchange).modelIdentifier
    fmu = kinds[version, interface](guid=md.guid, unzipDirectory=unzipped, modelIdentifier=identifier,
                                    instanceName="seed")
    fmu.instantiate()
    out = []
    if version == 2:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    else:
        fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    keep = lambda: out.append(bytes(fmu.serializeFMUState(fmu.getFMUState())))  # noqa: E731
    keep()
    if interface == "CS":
        fmu.doStep(0.0, 0.01)
        keep()
    fmu.terminate()
    fmu.freeInstance()
    return out


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    for index, model in enumerate(MODELS):
        for version in (2, 3):
            path = ROOT / "target" / "fmu" / ("fmi3" if version == 3 else "") / f"{model}.fmu"
            md = read_model_description(str(path))
            for interface in ("CS", "ME"):
                if (md.modelExchange if interface == "ME" else md.coSimulation) is None:
                    continue
                pick = (version - 2) | (2 if interface == "ME" else 0) | (index << 2)
                for k, data in enumerate(states(path, version, interface)):
                    name = f"{model}-fmi{version}-{interface}-{k}"
                    (OUT / name).write_bytes(bytes([pick]) + data)
                    print(name, len(data))


if __name__ == "__main__":
    main()
