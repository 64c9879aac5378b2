"""clfcert from Python: certify neural control Lyapunov functions for path following,
audit certificates, compute the certified figures, certify missions and run the runtime
monitor — the same Rust code as the ``clfcert`` command line.

A session::

    import clfcert
    model = clfcert.load_model("certificates/paper_car_2x6.onnx")
    car = clfcert.Vehicle.from_file("certificates/paper_car.toml")
    result = clfcert.certify(model, car)
    print(result.verdict, [(c.name, c.margin) for c in result.conditions])
    result.write_certificate("paper_car_2x6.cert.json")

Long calls release the GIL and stop on Ctrl-C (``KeyboardInterrupt``; nothing is written).
Every error is a ``clfcert.ClfcertError``: ``InputError`` (with ``file``, ``field`` and
``problem``), ``UsageError`` or ``InternalError``. The specification of what is proved is
``docs/math.md`` in the repository.
"""

from ._clfcert import (
    AnalyzeResult,
    AuditResult,
    CertifyResult,
    ClfcertError,
    Condition,
    Decision,
    Enclosure,
    InputError,
    InternalError,
    MissionResult,
    Model,
    Monitor,
    UsageError,
    Vehicle,
    __version__,
    analyze,
    audit,
    certify,
    load_model,
    mission,
)

__all__ = [
    "AnalyzeResult",
    "AuditResult",
    "CertifyResult",
    "ClfcertError",
    "Condition",
    "Decision",
    "Enclosure",
    "InputError",
    "InternalError",
    "MissionResult",
    "Model",
    "Monitor",
    "UsageError",
    "Vehicle",
    "__version__",
    "analyze",
    "audit",
    "certify",
    "load_model",
    "mission",
]
