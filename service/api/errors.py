"""Error bodies that can always be sent: the offending value shown safely, never a 500.

FastAPI's own handler echoes a rejected value into the 422 body; a NaN, an infinity or a
lone surrogate there cannot be encoded as JSON (or as UTF-8), and the request would end in a
500 instead. These handlers make every value in an error body JSON- and UTF-8-safe first.
"""

from __future__ import annotations

import logging
import math

from fastapi import FastAPI, Request
from fastapi import HTTPException as Refusal
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException

log = logging.getLogger("snoflo.api")

#: longest rendering of one rejected value in an error body [characters]
MAX_SHOWN = 200


def safe_text(text: str, limit: int | None = None) -> str:
    """`text` with lone surrogates escaped (\\udXXX), cut at `limit` characters if given."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        text = text.encode("utf-8", "backslashreplace").decode("utf-8")
    return text if limit is None or len(text) <= limit else text[:limit] + "..."


def json_safe(value):
    """A copy of `value` that JSON (allow_nan=False) and UTF-8 always encode.

    Non-finite floats become the strings 'NaN', 'Infinity', '-Infinity'; strings are passed
    through safe_text; anything else that is not JSON becomes its str().
    """
    if value is None or isinstance(value, bool | int):
        return value
    if isinstance(value, float):
        if math.isfinite(value):
            return value
        return "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
    if isinstance(value, str):
        return safe_text(value)
    if isinstance(value, bytes):
        return safe_text(value.decode("utf-8", "replace"))
    if isinstance(value, dict):
        return {safe_text(str(k)): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return safe_text(str(value))


def unprocessable(loc: list, msg: str, kind: str = "value_error", **extra) -> Refusal:
    """The 422 of a request the models accepted but the service refuses: one error at `loc`
    (['body', ...], ['query', name], ['path', name]), in the shape of the models' own."""
    return Refusal(422, [{"loc": loc, "type": kind, "msg": msg, **extra}])


async def _validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    errors = []
    for err in exc.errors():
        entry = {
            "loc": json_safe(list(err.get("loc", ()))),
            "msg": " ".join(json_safe(str(err.get("msg", ""))).split()),
            "type": json_safe(err.get("type", "value_error")),
        }
        if "input" in err:
            shown = json_safe(err["input"])
            entry["input"] = safe_text(shown, MAX_SHOWN) if isinstance(shown, str) else shown
        errors.append(entry)
    return JSONResponse({"detail": errors}, status_code=422)


async def _http_error(request: Request, exc: HTTPException) -> JSONResponse:
    return JSONResponse(
        {"detail": json_safe(exc.detail)}, status_code=exc.status_code, headers=exc.headers
    )


async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unhandled error on %s %s", request.method, request.url.path)
    return JSONResponse(
        {"detail": f"internal error ({type(exc).__name__}); details are in the server log"},
        status_code=500,
    )


def install(app: FastAPI) -> None:
    """Register the handlers on `app`."""
    # Starlette types a handler for any Exception; each of these takes the one it is for
    app.add_exception_handler(RequestValidationError, _validation_error)  # type: ignore[arg-type]
    app.add_exception_handler(HTTPException, _http_error)  # type: ignore[arg-type]
    app.add_exception_handler(Exception, _unexpected)
