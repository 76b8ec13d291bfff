"""sfc_tune.ray: the tuner's generations evaluated as Ray tasks (docs/python.md §12.4).

The tuner (an ask/tell :class:`sfc_tune.Tuner`) stays in the driver process; each
generation's genomes are cut into chunks, each chunk is one Ray task that scores its genomes
with :meth:`sfc_tune.Problem.evaluate` on a worker, and the costs are told back in order.
Fitness values are pure functions of the genome, the scenario, the tuning document and the
plant variants' seed, so the run is byte-identical to a local ``sfc-tune tune`` with the same
inputs, whatever the cluster, the chunk size or the number of workers::

    import ray, sfc_tune.ray as sr
    ray.init(address="auto")                  # or ray.init(address="ray://head:10001")
    spec = sr.ProblemSpec.from_files("scenario.json", "tuning.json", controller="sfc")
    outcome = sr.tune(spec, chunk=16)
    open("sfc-ff.json", "w").write(outcome.controller_json)

Workers receive the documents' text (no shared file system is needed), parse it once per
worker process and keep the problem for the following tasks. A URDF scenario that names its
URDF by ``path`` needs that file on the workers at the same path; embed it as ``text``
instead.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Dict, List, Optional

import numpy as np

import sfc_tune as st

try:
    import ray
except ImportError as e:  # pragma: no cover - exercised only without ray installed
    raise ImportError(
        "sfc_tune.ray needs Ray: pip install 'ray[default]' (or the 'ray' extra of sfc-tune)"
    ) from e


@dataclasses.dataclass(frozen=True)
class ProblemSpec:
    """The inputs of a tuning run as text, so a worker can rebuild the problem.

    ``scenario_source`` and ``tuning_source`` are the names the documents' provenance records
    (the paths as given to ``sfc-tune tune``, for byte-identical outputs); ``None`` texts are
    the embedded defaults. ``seed``, ``population`` and ``generations`` are the overrides of
    ``tune --seed --population --generations``.
    """

    controller: str = "sfc"
    scenario_text: Optional[str] = None
    scenario_source: str = ""
    tuning_text: Optional[str] = None
    tuning_source: str = ""
    joint: Optional[int] = None
    base_text: Optional[str] = None
    seed: Optional[int] = None
    population: Optional[int] = None
    generations: Optional[int] = None

    @staticmethod
    def from_files(
        scenario: Optional[str] = None,
        tuning: Optional[str] = None,
        controller: str = "sfc",
        joint: Optional[int] = None,
        base: Optional[str] = None,
        seed: Optional[int] = None,
        population: Optional[int] = None,
        generations: Optional[int] = None,
    ) -> "ProblemSpec":
        """Reads the files (``None``: the embedded default) into a spec."""

        def read(p: Optional[str]) -> Optional[str]:
            if p is None:
                return None
            with open(p, "r", encoding="utf-8") as f:
                return f.read()

        return ProblemSpec(
            controller=controller,
            scenario_text=read(scenario),
            scenario_source=str(scenario) if scenario is not None else "",
            tuning_text=read(tuning),
            tuning_source=str(tuning) if tuning is not None else "",
            joint=joint,
            base_text=read(base),
            seed=seed,
            population=population,
            generations=generations,
        )

    def build(self) -> st.Problem:
        """The problem (validated; a bad document raises :class:`sfc_tune.DocumentError`)."""
        scenario = (
            None
            if self.scenario_text is None
            else st.Scenario.parse(self.scenario_text, self.scenario_source)
        )
        tuning = (
            None
            if self.tuning_text is None
            else st.Tuning.parse(self.tuning_text, self.tuning_source)
        )
        base = (
            None
            if self.base_text is None
            else st.Controller.parse(self.base_text, "<base>")
        )
        return st.Problem(
            scenario=scenario,
            tuning=tuning,
            controller=self.controller,
            joint=self.joint,
            base=base,
            seed=self.seed,
            population=self.population,
            generations=self.generations,
        )


# One problem per spec per worker process, built at the first task that needs it.
_PROBLEMS: Dict[ProblemSpec, st.Problem] = {}


def _problem(spec: ProblemSpec) -> st.Problem:
    p = _PROBLEMS.get(spec)
    if p is None:
        p = _PROBLEMS[spec] = spec.build()
    return p


@ray.remote
def _evaluate(spec: ProblemSpec, genomes: np.ndarray, threads: Optional[int]) -> np.ndarray:
    return _problem(spec).evaluate(genomes, threads=threads)


@dataclasses.dataclass
class Outcome:
    """A finished run: the tuned controller and history as ``tune`` writes them, and timing."""

    controller_json: str
    history_csv: str
    best_cost: float
    generations: int
    evaluations: int
    tasks: int
    wall_s: float


def evaluate(
    spec: ProblemSpec,
    genomes: np.ndarray,
    chunk: int = 64,
    threads_per_task: Optional[int] = 1,
    spec_ref: Optional["ray.ObjectRef"] = None,
) -> np.ndarray:
    """The costs of the rows of ``genomes`` as Ray tasks of ``chunk`` genomes each (the
    problem's lockstep batch is 8 genomes: chunks that are multiples of 8 use it fully),
    each task on ``threads_per_task`` threads of its worker; in row order."""
    if chunk < 1:
        raise ValueError(f"chunk must be at least 1, got {chunk}")
    ref = spec_ref if spec_ref is not None else ray.put(spec)
    parts: List["ray.ObjectRef"] = [
        _evaluate.remote(ref, genomes[i : i + chunk], threads_per_task)
        for i in range(0, len(genomes), chunk)
    ]
    if not parts:
        return np.zeros(0)
    return np.concatenate(ray.get(parts))


def tune(
    spec: ProblemSpec,
    chunk: int = 64,
    threads_per_task: Optional[int] = 1,
    checkpoint: Optional[bytes] = None,
) -> Outcome:
    """Runs the tuner of ``spec`` with every generation evaluated as Ray tasks on the
    cluster ``ray.init`` connected to (continuing the run of ``checkpoint`` bytes if given).
    The result is byte-identical to ``sfc-tune tune`` with the same inputs."""
    t0 = time.perf_counter()
    problem = spec.build()
    tuner = (
        st.Tuner(problem)
        if checkpoint is None
        else st.Tuner.resume(problem, checkpoint)
    )
    ref = ray.put(spec)
    tasks = 0
    while (genomes := tuner.ask()) is not None:
        tuner.tell(evaluate(spec, genomes, chunk, threads_per_task, spec_ref=ref))
        tasks += -(-len(genomes) // chunk)
    best = tuner.best()
    return Outcome(
        controller_json=tuner.result().to_json(),
        history_csv=tuner.history_csv(),
        best_cost=float(best[1]) if best is not None else float("nan"),
        generations=int(tuner.generation or 0),
        evaluations=int(tuner.evaluations),
        tasks=tasks,
        wall_s=time.perf_counter() - t0,
    )
