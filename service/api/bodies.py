"""Request bodies validated in the thread pool, not on the event loop.

FastAPI validates a body model on its event loop, before the endpoint runs. Validating a
RunConfig runs no compiled code (numerics.dt = "auto" is estimated from a table), but a sweep
of many configs takes a while, and on the event loop that would hold every other request of
the server until it ends. These bodies reach the route unvalidated (the schema stays the
model's) and are validated by a plain dependency, which FastAPI runs in its thread pool; a
rejection is the same 422 FastAPI gives.
"""

from __future__ import annotations

from typing import Annotated, Any, TypeVar

from fastapi import Body, Depends
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, PlainValidator, ValidationError

from snoflo.solver.config import RunConfig

from .deps import SettingsDep
from .schemas import SweepCreate

M = TypeVar("M", bound=BaseModel)


def validated(model: type[M], raw: Any, context: dict | None = None) -> M:
    """`raw` as a `model` (validated with `context`), or RequestValidationError located in
    the body."""
    try:
        return model.model_validate(raw, from_attributes=True, context=context)
    except ValidationError as err:
        errors = [{**e, "loc": ("body", *e["loc"])} for e in err.errors()]
        raise RequestValidationError(errors, body=raw) from None


def _unvalidated(model: type[BaseModel]) -> PlainValidator:
    """Pass a body through as parsed JSON, its schema the model's."""
    return PlainValidator(lambda raw: raw, json_schema_input_type=model)


def run_config_body(config: Annotated[Any, _unvalidated(RunConfig), Body()]) -> RunConfig:
    """The request's RunConfig, validated off the event loop."""
    return validated(RunConfig, config)


def sweep_body(
    body: Annotated[Any, _unvalidated(SweepCreate), Body()], settings: SettingsDep
) -> SweepCreate:
    """The request's SweepCreate (its base a RunConfig, its combinations within the
    service's cap), validated off the event loop."""
    return validated(SweepCreate, body, {"max_sweep_runs": settings.max_sweep_runs})


RunConfigBody = Annotated[RunConfig, Depends(run_config_body)]
SweepBody = Annotated[SweepCreate, Depends(sweep_body)]
