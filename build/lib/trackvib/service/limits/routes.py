from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path

from trackvib.service.api.deps import (
    AS_VIEWER,
    AdminDep,
    PageDep,
    SessionDep,
    error,
    not_found,
)
from trackvib.service.audit import trail as audit
from trackvib.service.core.models import LimitSetRow
from trackvib.service.core.schemas import DbId, ErrorOut, Page
from trackvib.service.limits import store as limit_store
from trackvib.service.limits.schemas import (
    LimitSetIn,
    LimitSetOut,
    LimitSetUpdate,
    LimitSetVersionOut,
    LimitSetVersionsOut,
)

router = APIRouter(prefix="/limit-sets", tags=["limit sets"], dependencies=AS_VIEWER)
Name = Annotated[str, Path(max_length=100)]
Version = Annotated[DbId, Path()]
ERRORS = {404: {"model": ErrorOut}, 409: {"model": ErrorOut}, 422: {"model": ErrorOut}}


def _get(session, name: str) -> LimitSetRow:
    row = limit_store.get_limit_set(session, name)
    if row is None:
        raise not_found("limit set", repr(name), ["path", "name"])
    return row


def _quantities(session, body: LimitSetIn | LimitSetUpdate) -> dict:
    """The body's quantities; 422 when they are empty or leave out a quantity the default set
    checks, unless ``allow_missing`` lists exactly the ones left out."""
    quantities = body.quantities.model_dump(mode="json", exclude_none=True)
    default = limit_store.get_default_limit_set(session)
    shipped = (default.quantities if default else {}) or {}
    # a quantity the default set does not check (enabled false) is not dropped by leaving it out
    off = {q for q, r in shipped.items() if isinstance(r, dict) and r.get("enabled") is False}
    missing = [q for q in shipped if q not in quantities and q not in off]
    allowed = [q for q in dict.fromkeys(body.allow_missing) if q not in off]
    if sorted(missing) == sorted(allowed) and (quantities or missing):
        return quantities
    if missing or not quantities:
        what = (
            "a limit set with no quantities switches every check off"
            if not quantities
            else "the limit set leaves out quantities the default set has"
        )
        how = (
            f": missing {', '.join(missing)}; to do so on purpose, pass "
            f'"allow_missing": {missing!r} (exactly those)'
            if missing
            else ""
        )
        raise error(422, what + how, ["body", "quantities"], "missing_quantities", missing=missing)
    raise error(
        422,
        "allow_missing must list exactly the quantities left out "
        f"({', '.join(missing) or 'none'}), not {', '.join(allowed)}",
        ["body", "allow_missing"],
        "allow_missing_mismatch",
        missing=missing,
    )


@router.get("", response_model=Page[LimitSetOut], summary="Limit sets, the default first")
def list_limit_sets(session: SessionDep, page: PageDep) -> dict:
    rows, total = limit_store.list_limit_sets(session, page.limit, page.offset)
    return {
        "items": [LimitSetOut.model_validate(r) for r in rows],
        "total": total,
        "limit": page.limit,
        "offset": page.offset,
    }


@router.post(
    "",
    status_code=201,
    response_model=LimitSetOut,
    responses=ERRORS,
    summary="Create a limit set (version 1)",
)
def create_limit_set(body: LimitSetIn, session: SessionDep, principal: AdminDep) -> dict:
    if limit_store.get_limit_set(session, body.name) is not None:
        raise error(
            409, f"limit set {body.name!r} exists (PUT to change it)", ["body", "name"], "exists"
        )
    row = LimitSetRow(
        name=body.name,
        description=body.description,
        sources=body.sources,
        quantities=_quantities(session, body),
        exceedance_probability=body.exceedance_probability,
        is_default=False,
        version=1,
    )
    session.add(row)
    session.flush()
    audit.save_version(session, row, principal.name)
    audit.record(
        session,
        principal.name,
        "limit_set.create",
        "limit_set",
        row.name,
        after=audit.limit_set_state(row),
    )
    session.commit()
    return LimitSetOut.model_validate(row)


@router.get("/{name}", response_model=LimitSetOut, responses=ERRORS, summary="One limit set")
def get_limit_set(name: Name, session: SessionDep) -> dict:
    return LimitSetOut.model_validate(_get(session, name))


@router.get(
    "/{name}/versions",
    response_model=LimitSetVersionsOut,
    responses=ERRORS,
    summary="Every saved version of a limit set, newest first",
)
def list_limit_set_versions(name: Name, session: SessionDep) -> dict:
    _get(session, name)
    rows = audit.list_versions(session, name)
    return {"items": [LimitSetVersionOut.model_validate(r) for r in rows]}


@router.get(
    "/{name}/versions/{version}",
    response_model=LimitSetVersionOut,
    responses=ERRORS,
    summary="One version of a limit set",
)
def get_limit_set_revision(name: Name, version: Version, session: SessionDep) -> LimitSetVersionOut:
    _get(session, name)
    row = audit.get_version(session, name, version)
    if row is None:
        raise not_found(f"version of limit set {name!r}", version, ["path", "version"])
    return LimitSetVersionOut.model_validate(row)


@router.put(
    "/{name}",
    response_model=LimitSetOut,
    responses=ERRORS,
    summary="Replace a limit set's description, sources and quantities (a new version)",
)
def replace_limit_set(
    name: Name, body: LimitSetUpdate, session: SessionDep, principal: AdminDep
) -> dict:
    row = _get(session, name)
    quantities = _quantities(session, body)
    before = audit.limit_set_state(row)
    row.description, row.sources = body.description, body.sources
    row.quantities = quantities
    row.exceedance_probability = body.exceedance_probability
    row.version = (row.version or 1) + 1
    session.flush()
    audit.save_version(session, row, principal.name)
    audit.record(
        session,
        principal.name,
        "limit_set.replace",
        "limit_set",
        row.name,
        before=before,
        after=audit.limit_set_state(row),
        comment=f"allow_missing: {', '.join(body.allow_missing)}" if body.allow_missing else None,
    )
    session.commit()
    return LimitSetOut.model_validate(row)


@router.delete(
    "/{name}",
    status_code=204,
    responses=ERRORS,
    summary="Delete a limit set (its versions go with it; the audit trail keeps the last)",
)
def delete_limit_set(name: Name, session: SessionDep, principal: AdminDep) -> None:
    row = _get(session, name)
    if row.is_default:
        raise error(
            409, "the default limit set cannot be deleted", ["path", "name"], "default_limit_set"
        )
    audit.record(
        session,
        principal.name,
        "limit_set.delete",
        "limit_set",
        row.name,
        before=audit.limit_set_state(row),
    )
    for ver in audit.list_versions(session, name):
        session.delete(ver)
    session.delete(row)
    session.commit()
