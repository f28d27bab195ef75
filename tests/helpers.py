"""Helpers the tests share: random valid parameter sets, the FMUs' output names, comparisons."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from gustfmu_contract.section import section_interface
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import SectionParameters

#: Programs and scripts the tests run as separate processes.
SCRIPTS = Path(__file__).parent / "scripts"
#: The FMI headers shipped with fmpy.
FMI_C_CODE = Path(__import__("fmpy").__file__).parent / "c-code"
#: Every output of the FMUs, in order (the contract's).
ALL_OUTPUTS = tuple(v.name for v in section_interface(build_model()).outputs)


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest deviation of ``a`` from ``b`` relative to the largest ``|b|``."""
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))


def random_section(rng: np.random.Generator) -> SectionParameters:
    """A random, physically valid section (rejection-sampled for a positive definite mass matrix)."""
    while True:
        b = rng.uniform(0.3, 3.0)
        m = rng.uniform(5.0, 120.0)
        e = rng.uniform(-0.6, 0.5)
        a = rng.uniform(max(e, -0.5) + 0.05, 0.95)
        try:
            return SectionParameters(
                b=b,
                e=e,
                a=a,
                m=m,
                I_alpha=rng.uniform(0.15, 0.6) * m * b * b,
                I_beta=rng.uniform(0.005, 0.03) * m * b * b,
                S_alpha=rng.uniform(-0.1, 0.3) * m * b,
                S_beta=rng.uniform(0.0, 0.08) * m * b,
                omega_h=rng.uniform(5.0, 80.0),
                omega_alpha=rng.uniform(20.0, 200.0),
                omega_beta=rng.uniform(10.0, 200.0),
                rho=rng.uniform(0.3, 1.3),
                U=rng.uniform(5.0, 150.0),
            )
        except ValueError:
            continue


def random_sections(count: int, seed: int) -> list[SectionParameters]:
    rng = np.random.default_rng(seed)
    return [random_section(rng) for _ in range(count)]


class ModelExchange:
    """One model-exchange instance of an FMU (FMI 2.0 or 3.0) under fmpy, in continuous-time mode,
    with the calls the tests need named alike for both versions; messages go to :attr:`messages`."""

    def __init__(self, fmu: Path, folder: Path) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Model
        from fmpy.fmi3 import FMU3Model

        self.md = read_model_description(str(fmu))
        self.version = int(self.md.fmiVersion[0])
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.n = self.md.numberOfContinuousStates
        self.messages: list[str] = []
        kind = FMU2Model if self.version == 2 else FMU3Model
        self.fmu = kind(guid=self.md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(folder)),
                        modelIdentifier=self.md.modelExchange.modelIdentifier, instanceName="me")
        if self.version == 2:
            from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, \
                fmi2CallbackFreeMemoryTYPE
            from fmpy import calloc, free

            self._callbacks = fmi2CallbackFunctions()
            self._callbacks.logger = fmi2CallbackLoggerTYPE(lambda _e, _n, _s, _c, message: self.messages.append(
                message.decode()))
            self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self.fmu.instantiate(callbacks=self._callbacks)
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
            self.fmu.newDiscreteStates()
            self._get, self._set = self.fmu.getReal, self.fmu.setReal
            self._dx = self.fmu.getDerivatives
        else:
            self.fmu.instantiate(logMessage=lambda _e, _s, _c, message: self.messages.append(message.decode()))
            self.fmu.enterInitializationMode(startTime=0.0)
            self.fmu.exitInitializationMode()
            self.fmu.updateDiscreteStates()
            self._get, self._set = self.fmu.getFloat64, self.fmu.setFloat64
            self._dx = self.fmu.getContinuousStateDerivatives
        self.fmu.enterContinuousTimeMode()
        self._x = (ctypes.c_double * self.n)()

    def set(self, time: float, x: np.ndarray, inputs: dict[str, float]) -> None:
        """Set the time, the states and the inputs."""
        self.fmu.setTime(time)
        self._x[:] = np.asarray(x, dtype=float)
        self.fmu.setContinuousStates(self._x, self.n)
        self._set([self.vr[k] for k in inputs], [float(v) for v in inputs.values()])

    def derivatives(self) -> np.ndarray:
        dx = (ctypes.c_double * self.n)()
        self._dx(dx, self.n)
        return np.array(dx)

    def get(self, names: list[str] | tuple[str, ...]) -> np.ndarray:
        return np.array(self._get([self.vr[n] for n in names]))

    def jacobian(self, unknowns: list[str], knowns: list[str]) -> np.ndarray:
        """d unknowns / d knowns, a column per seed (directional derivatives)."""
        u, k = [self.vr[n] for n in unknowns], [self.vr[n] for n in knowns]
        return np.column_stack([self.fmu.getDirectionalDerivative(u, k, list(np.eye(len(k))[j]))
                                for j in range(len(k))])

    def free(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()



def check_document(document: str, doc: dict, convention: str | None = None) -> None:
    """Names and units (:mod:`gustfmu.document_keys`): the ``units`` map covers every number of ``doc``, and
    each deprecated key of ``document`` for ``convention`` carries its canonical key's number (which is there).

    For ``"paper"`` (``results.json``) the deprecated keys of its parts (``paper mft``, ...) are checked in
    each convention's part."""
    from gustfmu.document_keys import uncovered

    assert uncovered(doc) == []
    if document != "paper":
        _check_aliases(document, doc, convention)
        return
    for name, res in doc["conventions"].items():
        for part, docs in {"paper mft": [res["mft"]], "paper one-minus-cosine": [res["one_minus_cosine"]],
                           "paper energy row": res["omega_beta_sweep"]["rows"]}.items():
            for d in docs:
                _check_aliases(part, d, name)


def _check_aliases(document: str, doc: dict, convention: str | None) -> None:
    from gustfmu.document_keys import DEPRECATED_KEYS

    for d in DEPRECATED_KEYS:
        if d.document == document and d.convention in (None, convention):
            canonical = doc
            for key in d.new.split("."):
                canonical = canonical[key]
            assert doc[d.old] == canonical, (document, d)
