"""Request and response models of /auth, /users and /tokens."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from trackvib.service.auth.roles import Role

NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.@-]*$"
# A user name: the one rule of the API (UserIn) and of the CLI and store (user_name_problem)
UserName = Annotated[
    str,
    Field(
        min_length=1,
        max_length=100,
        pattern=NAME_PATTERN,
        description="1 to 100 of A-Z a-z 0-9 _ . @ -, starting with a letter or digit",
    ),
]
_USER_NAME = TypeAdapter(UserName)


def user_name_problem(name: str) -> str | None:
    """Why ``name`` is not a valid user name (None when it is): the same check as the API's."""
    try:
        _USER_NAME.validate_python(name)
    except ValidationError as err:
        return (
            f"invalid user name {name[:120]!r}: {err.errors()[0]['msg']} (a user name has 1 to "
            "100 of the characters A-Z a-z 0-9 _ . @ -, the first a letter or digit)"
        )
    return None


class LoginIn(BaseModel):
    model_config = ConfigDict(extra="forbid")

    username: str = Field(min_length=1, max_length=100)
    password: str = Field(min_length=1, max_length=1000)


class MeOut(BaseModel):
    name: str
    role: Role


class LoginOut(BaseModel):
    token: str = Field(description="Send as `Authorization: Bearer TOKEN`")
    token_type: str = "bearer"
    user: MeOut


class UserIn(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: UserName
    role: Role
    password: str | None = Field(
        None, min_length=8, max_length=1000, description="None: a token-only user (no login)"
    )


class RoleIn(BaseModel):
    model_config = ConfigDict(extra="forbid")

    role: Role = Field(description="One of GET /roles")


class OperationRoleOut(BaseModel):
    method: str = Field(description="HTTP method")
    path: str = Field(description="Path under /api/v1, with its {parameters}")
    role: str | None = Field(
        description="The lowest role allowed; null: no role is checked (a public route, or "
        "one that checks its own key)"
    )


class RolesOut(BaseModel):
    items: list[str] = Field(description="The roles, lowest first; each can do all before it")
    actions: dict[str, str] = Field(
        description="Each dashboard action (service/auth/roles.py ACTIONS) and the lowest role "
        "it needs, read from the role checks of the routes it calls"
    )
    operations: list[OperationRoleOut] = Field(
        description="Every API operation and the lowest role its route checks"
    )


class UserOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)

    id: int
    name: str
    role: Role
    disabled: bool
    can_log_in: bool = False
    created_at: datetime


class TokenIn(BaseModel):
    model_config = ConfigDict(extra="forbid")

    user: str = Field(min_length=1, max_length=100, description="An existing user's name")
    role: Role | None = Field(None, description="At most the user's role (default: the user's)")
    name: str = Field("api", min_length=1, max_length=100, description="What the token is for")


class TokenOut(BaseModel):
    id: int
    name: str
    role: Role
    user: str
    created_at: datetime
    last_used_at: datetime | None
    expires_at: datetime | None
    revoked_at: datetime | None


class TokenCreated(TokenOut):
    token: str = Field(description="The secret: shown once, stored only as a hash")
