"""sfc_tune: Sectorial Fuzzy Controllers plus feedforward for robot arms, from Python.

The same library as the ``sfc-tune`` command line (docs/python.md): documents are loaded and
validated as the CLI loads them (a bad one raises :class:`DocumentError` with the CLI's
message, naming the file, the field and the rule), simulations return numpy arrays, the
tuner's fitness of many genomes runs in lockstep batches on all cores with the GIL released,
and the tuner is an ask/tell object so any driver (a loop, Optuna, Ray) can supply costs::

    import sfc_tune as st
    problem = st.Problem(controller="pd")            # the paper's arm, embedded tuning document
    tuner = st.Tuner(problem)
    while (genomes := tuner.ask()) is not None:
        tuner.tell(problem.evaluate(genomes))
    tuned = tuner.result()                           # the controller `sfc-tune tune` writes
    print(tuned.to_json())
"""

from __future__ import annotations

import json
from typing import Any, Dict, Optional, Union

import numpy as np

from ._native import (
    Controller,
    DocumentError,
    Problem,
    Scenario,
    SimulationError,
    Tuner,
    Tuning,
    __version__,
)
from . import _native

__all__ = [
    "Controller",
    "DocumentError",
    "Problem",
    "Scenario",
    "SimulationError",
    "Tuner",
    "Tuning",
    "check",
    "describe",
    "score",
    "sfc_map",
    "simulate",
    "__version__",
]


def simulate(controller: Controller, scenario: Optional[Scenario] = None) -> Dict[str, Any]:
    """Simulates ``controller`` on ``scenario`` (default: the embedded paper scenario).

    Returns a dict with ``t`` (s, shape (samples,)), ``q_desired`` and ``q`` (rad) and
    ``tau`` (applied torque, N m), each of shape (samples, joints), and ``metrics``: the
    ``sfc-tune/metrics@1`` document that ``sfc-tune simulate --json`` writes, as a dict.
    Raises :class:`SimulationError` when the simulation diverges.
    """
    out = _native.simulate(controller, scenario)
    out["metrics"] = json.loads(out["metrics"])
    return out


def sfc_map(
    controller: Controller,
    joint: int,
    e_deg: Union[float, np.ndarray],
    ed_deg: Union[float, np.ndarray],
) -> np.ndarray:
    """The SFC map phi (N m) of joint ``joint`` (1-based) of an ``sfc_ff`` controller at the
    position errors ``e_deg`` (deg) and velocity errors ``ed_deg`` (deg/s), broadcast
    together as numpy arrays; the values ``sfc-tune eval`` prints, bit for bit."""
    a, b = np.broadcast_arrays(
        np.asarray(e_deg, dtype=np.float64), np.asarray(ed_deg, dtype=np.float64)
    )
    return _native.sfc_map(
        controller, joint, np.ascontiguousarray(a), np.ascontiguousarray(b)
    )


def check(
    controller: Union[Controller, str],
    scenario: Optional[Scenario] = None,
    uncertainty: Optional[float] = None,
    samples: Optional[int] = None,
    require_certificate: bool = False,
) -> Dict[str, Any]:
    """The design report of ``sfc-tune check --json`` (``sfc-tune/check@1``) as a dict: the
    sectorial conditions and properties P1-P6 per joint, and for a valid SFC+ff the robot
    constants, Theorem 1 and (with ``uncertainty``, e.g. 0.1 for +-10 %) the sensitivity
    bound on ``scenario``'s nominal arm. ``controller`` is a loaded :class:`Controller` or
    a path; a path whose joints violate a condition is reported (``exit_code`` 1), not
    raised, as the CLI does. ``exit_code`` is what the CLI would exit with."""
    if isinstance(controller, Controller):
        text, source = controller.to_json(), controller.source
    else:
        source = str(controller)
        with open(source, "r", encoding="utf-8") as f:
            text = f.read()
    return json.loads(
        _native.check_json(
            text, source, scenario, uncertainty, samples, require_certificate
        )
    )


def describe(problem: Problem) -> Dict[str, Any]:
    """What ``sfc-tune evaluate --describe`` prints: dimension, bounds, digests."""
    return json.loads(problem.describe_json())


def score(problem: Problem, genome: np.ndarray) -> Dict[str, Any]:
    """One genome's cost terms (``terms``) and per-joint metrics (``metrics``) on the nominal
    scenario, as ``sfc-tune evaluate --metrics`` gives them."""
    return json.loads(problem.score_json(list(map(float, genome))))
