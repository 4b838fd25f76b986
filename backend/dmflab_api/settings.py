"""Server settings, read once from the environment (docs/api.md, "Settings").

`Settings.from_env()` reads the `DMFLAB_*` variables through pydantic-settings; `Settings(...)` takes
keyword arguments only and never looks at the environment (tests and the CLI build their own). An
empty variable means "the default". Every field's variable is `DMFLAB_<FIELD NAME IN CAPITALS>`,
except `bind_host`, which only `dmflab serve --host` sets.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from contextvars import ContextVar
from pathlib import Path
from typing import Annotated, Any, ClassVar

from annotated_types import Ge, Le
from pydantic import Field, ValidationError, field_validator, model_validator
from pydantic_settings import BaseSettings, EnvSettingsSource, NoDecode, PydanticBaseSettingsSource, SettingsConfigDict
from pydantic_settings.sources.utils import parse_env_vars

from .static import default_frontend_dir

AUTH_MODES = ("none", "token")
ENV_PREFIX = "DMFLAB_"
#: fields no environment variable sets (the CLI's bind address)
_NOT_FROM_ENV = frozenset({"bind_host"})

# the mapping `from_env` reads (os.environ unless a dict is given); a context variable so that two
# threads reading different mappings do not see each other's
_ENV: ContextVar[Mapping[str, str] | None] = ContextVar("dmflab_settings_env", default=None)


def _comma_list(v: Any) -> tuple[str, ...]:
    """A comma-separated list (blank items dropped); a sequence is taken as it is."""
    if v is None:
        return ()
    items = v.split(",") if isinstance(v, str) else list(v)
    return tuple(str(x).strip() for x in items if str(x).strip())


class _MappingEnvSource(EnvSettingsSource):
    """pydantic-settings' environment source over the mapping `from_env` was given."""

    def _load_env_vars(self) -> Mapping[str, str | None]:
        env = _ENV.get()
        env = os.environ if env is None else env
        names = {ENV_PREFIX + n.upper() for n in self.settings_cls.model_fields if n not in _NOT_FROM_ENV}
        return parse_env_vars(
            {k: v for k, v in env.items() if k.upper() in names},
            self.case_sensitive,
            self.env_ignore_empty,
            self.env_parse_none_str,
        )


class Settings(BaseSettings):
    """Everything the server can be told. Sizes in their unit's name; times in seconds."""

    # ignored_types: a subclass may keep a plain class attribute set to None (the test suite's
    # PostgreSQL settings keep their cluster there) without pydantic taking it for a field
    model_config = SettingsConfigDict(
        env_prefix=ENV_PREFIX,
        env_ignore_empty=True,
        frozen=True,
        extra="forbid",
        case_sensitive=False,
        ignored_types=(type(None),),
    )
    _from_env: ClassVar[bool] = False

    data_dir: Path = Path("./data")
    database_url: str | None = None  # None: SQLite file data_dir/dmflab.db (WAL)
    workers: Annotated[int, Ge(1), Le(256)] = 2  # job worker processes
    analysis_workers: Annotated[int, Ge(1), Le(256)] = 2  # worker processes for the synchronous analyses
    dask_scheduler: str | None = None  # e.g. tcp://127.0.0.1:8786: jobs run on that cluster
    job_timeout_s: Annotated[float, Ge(0.1), Le(7 * 86400.0)] = 600.0  # hard limit of one job's run time [s]
    max_queued: Annotated[int, Ge(1), Le(100_000)] = 8  # queued + running jobs; beyond: 429
    sync_timeout_s: Annotated[float, Ge(0.1), Le(3600.0)] = 10.0  # compute limit of one synchronous analysis [s]
    max_body_kb: Annotated[int, Ge(1), Le(1_048_576)] = 2048  # JSON request body limit [KiB]
    max_upload_mb: Annotated[int, Ge(1), Le(100_000)] = 50  # dataset upload limit [MiB]
    frontend_dir: Path = Field(default_factory=default_frontend_dir)  # the dashboard's static files
    warmup: bool = True  # load the compiled kernels at start-up
    # bounded work and storage (docs/api.md, "Limits")
    sync_queue: Annotated[int, Ge(0), Le(10_000)] = 4  # synchronous requests waiting per lane beyond its workers
    sync_cheap_workers: Annotated[int, Ge(1), Le(64)] = 1  # workers of the cheap lane (light never queue behind heavy)
    sync_max_cost_s: Annotated[float, Ge(0.001), Le(1e6)] = 8.0  # estimate above which a request goes to its job [s]
    sync_cheap_cost_s: Annotated[float, Ge(0.0), Le(1e6)] = (
        1.0  # estimate up to which a request takes the cheap lane [s]
    )
    limit_concurrency: Annotated[int, Ge(4), Le(1_000_000)] = (
        200  # open connections + tasks uvicorn serves; beyond: 503
    )
    timeout_keep_alive_s: Annotated[int, Ge(1), Le(3600)] = 5  # idle keep-alive connection closed after [s]
    header_timeout_s: Annotated[float, Ge(0.1), Le(3600.0)] = 10.0  # request line and headers must arrive within [s]
    db_busy_timeout_s: Annotated[float, Ge(0.01), Le(600.0)] = 5.0  # SQLite: a writer waits this long for the lock [s]
    max_csv_columns: Annotated[int, Ge(1), Le(10_000)] = 64  # CSV upload: columns
    max_csv_rows: Annotated[int, Ge(1), Le(1_000_000_000)] = 2_000_000  # CSV upload: data rows
    max_cell_chars: Annotated[int, Ge(8), Le(100_000)] = 100  # CSV upload: characters of one cell (header names too)
    quota_mb: Annotated[int, Ge(0), Le(100_000_000)] = 1024  # storage per user (datasets + results); 0: none [MiB]
    result_retention_days: Annotated[float, Ge(0.0), Le(36_500.0)] = 30.0  # finished jobs deleted after; 0: kept [days]
    # security (docs/security.md)
    auth: str = "none"  # "none" | "token": Bearer tokens (API tokens, OIDC JWTs) required
    allowed_hosts: Annotated[tuple[str, ...], NoDecode] = ()  # Host names accepted besides loopback and the bind host
    cors_origins: Annotated[
        tuple[str, ...], NoDecode
    ] = ()  # origins granted CORS (trusted for state-changing requests)
    bind_host: str | None = None  # the address `dmflab serve` listens on (its Host is accepted)
    oidc_jwks: str | None = None  # JWKS file path or https URL: OIDC bearer JWTs accepted too
    oidc_issuer: str | None = None  # required `iss` of those JWTs
    oidc_audience: str | None = None  # required `aud` of those JWTs
    oidc_user_claim: str = "sub"  # claim naming the user
    oidc_admin_claim: str | None = None  # "claim=value": a JWT whose claim holds (or lists) value is admin
    # failed authentications (a bearer token refused) per remote address in auth_fail_window_s; beyond: 429
    auth_fail_limit: Annotated[int, Ge(0), Le(1_000_000)] = 10  # 0: no limit
    auth_fail_window_s: Annotated[float, Ge(1.0), Le(86400.0)] = 60.0  # the window of auth_fail_limit [s]
    token_rate_per_min: Annotated[int, Ge(0), Le(1_000_000)] = 0  # requests per token (user) per minute; 0: none

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,
        file_secret_settings: PydanticBaseSettingsSource,
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        # keyword arguments only, unless from_env asked for the environment (no .env file, no secrets dir)
        if _ENV.get() is None:
            return (init_settings,)
        return (init_settings, _MappingEnvSource(settings_cls))

    @field_validator("allowed_hosts", mode="before")
    @classmethod
    def _hosts(cls, v: Any) -> tuple[str, ...]:
        return tuple(h.lower() for h in _comma_list(v))

    @field_validator("cors_origins", mode="before")
    @classmethod
    def _origins(cls, v: Any) -> tuple[str, ...]:
        return tuple(o.rstrip("/") for o in _comma_list(v))

    @field_validator("auth", mode="before")
    @classmethod
    def _auth_mode(cls, v: Any) -> Any:
        return v.strip().lower() if isinstance(v, str) else v

    @model_validator(mode="after")
    def _check_auth(self) -> Settings:
        if self.auth not in AUTH_MODES:
            raise ValueError(f"DMFLAB_AUTH / --auth {self.auth!r}: must be one of {', '.join(AUTH_MODES)}")
        return self

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None) -> Settings:
        """The settings the `DMFLAB_*` variables of `env` (default: os.environ) give; a bad value raises
        ValueError naming the variable and its rule, e.g. "DMFLAB_WORKERS='zero': must be an integer in
        [1, 256]"."""
        env = dict(os.environ if env is None else env)
        token = _ENV.set(env)
        try:
            return cls()
        except ValidationError as exc:
            raise ValueError(_env_error(cls, exc, env)) from None
        finally:
            _ENV.reset(token)

    def with_(self, **changes: Any) -> Settings:
        """A copy with `changes` applied and validated again (ValueError naming the rule broken)."""
        try:
            return type(self)(**{**{n: getattr(self, n) for n in type(self).model_fields}, **changes})
        except ValidationError as exc:
            raise ValueError(
                "; ".join(
                    str(e.get("ctx", {}).get("error") or f"{'.'.join(map(str, e['loc']))}: {e['msg']}")
                    for e in exc.errors()
                )
            ) from None

    @property
    def auth_on(self) -> bool:
        return self.auth != "none"

    @property
    def resolved_database_url(self) -> str:
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(self.data_dir / 'dmflab.db').resolve()}"


def _env_error(cls: type[Settings], exc: ValidationError, env: Mapping[str, str]) -> str:
    """One line per bad variable, in the words of the rule it broke."""
    lines = []
    upper = {k.upper(): v for k, v in env.items()}
    for err in exc.errors():
        if not err["loc"]:
            lines.append(str(err.get("ctx", {}).get("error", err["msg"])))
            continue
        name = str(err["loc"][0])
        var = ENV_PREFIX + name.upper()
        field = cls.model_fields.get(name)
        low = next((m.ge for m in (field.metadata if field else ()) if isinstance(m, Ge)), None)
        high = next((m.le for m in (field.metadata if field else ()) if isinstance(m, Le)), None)
        annotation = field.annotation if field else None
        kind = "an integer" if annotation is int else "a number" if annotation is float else None
        if kind is not None and low is not None and high is not None:
            rule = f"must be {kind} in [{low}, {high}]"
        else:
            rule = err["msg"]
        lines.append(f"{var}={upper.get(var)!r}: {rule}")
    return "; ".join(lines)
