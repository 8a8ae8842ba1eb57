"""Run the Alembic migrations in migrations/ programmatically."""

from __future__ import annotations

import os
from pathlib import Path

from alembic import command
from alembic.config import Config

from trackvib.service.core.db import ensure_sqlite_dir
from trackvib.service.core.settings import REPO_ROOT


def alembic_config(database_url: str) -> Config:
    root = Path(os.environ.get("TRACKVIB_MIGRATIONS_DIR", REPO_ROOT / "migrations"))
    ini = REPO_ROOT / "alembic.ini"
    cfg = Config(str(ini)) if ini.is_file() else Config()
    cfg.set_main_option("script_location", str(root))
    cfg.set_main_option("sqlalchemy.url", database_url.replace("%", "%%"))
    cfg.attributes["configure_logger"] = False
    return cfg


def upgrade(database_url: str, revision: str = "head") -> None:
    ensure_sqlite_dir(database_url)
    command.upgrade(alembic_config(database_url), revision)


def downgrade(database_url: str, revision: str = "base") -> None:
    command.downgrade(alembic_config(database_url), revision)
