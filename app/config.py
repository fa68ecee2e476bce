"""Settings read from the environment (prefix ``AGENTICSWARM_``), one cached instance.

Everything an operator may tune lives here: solver limits and weights, grid and
safety margins, backends, data directory. Algorithms receive the values they need
as arguments; only services and the CLI read settings.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, SecretStr
from pydantic_settings import BaseSettings, SettingsConfigDict


class ConfiguredKey(BaseModel):
    """An API key configured in settings: only the SHA-256 of the token is kept (never the token)."""

    model_config = ConfigDict(extra="forbid")

    name: str = Field(min_length=1, max_length=64, description="Principal: recorded in the audit log and as owner.")
    role: Literal["viewer", "operator", "admin"]
    sha256: str = Field(pattern=r"^[0-9a-fA-F]{64}$", description="Hex SHA-256 of the token.")
    own_missions: bool = Field(False, description="Only missions this principal created are visible to the key.")


class VehicleConnection(BaseModel):
    """How the MAVSDK backend reaches one vehicle."""

    model_config = ConfigDict(extra="forbid")

    url: str = Field(min_length=4, max_length=256, pattern=r"^[a-z]+://",
                     description="MAVSDK connection URL: udpin://0.0.0.0:14541, udpout://host:port, tcpout://host:5770, "
                     "serial:///dev/ttyUSB0:57600.")
    system_id: int = Field(ge=1, le=255, description="MAVLink system id the vehicle announces (unique in the fleet).")
    autopilot: Literal["px4", "ardupilot"] | None = Field(None, description="Expected autopilot; checked when given.")
    signing_key: SecretStr | None = Field(
        None, min_length=1, max_length=256, description="MAVLink 2 message signing for this vehicle: 64 hex digits "
        "(the 32-byte key) or a passphrase (its SHA-256 is the key, as MAVProxy's `signing setup`). The vehicle "
        "must hold the same key; frames from it that are unsigned or signed otherwise are dropped. Never logged "
        "(a secret, like llm_api_key); udpin/udpout/tcpout links only.")


class Settings(BaseSettings):
    """Service configuration; every field can be set as ``AGENTICSWARM_<NAME>``."""

    model_config = SettingsConfigDict(env_prefix="AGENTICSWARM_", extra="ignore")

    # --- service ---------------------------------------------------------
    host: str = "127.0.0.1"
    port: int = 8000
    data_dir: Path = Path("./data")
    log_level: str = "INFO"
    log_json: bool = Field(True, description="One JSON object per log line (false: plain text for a terminal).")
    max_upload_bytes: int = Field(
        25 * 1024 * 1024, gt=0, description="Largest request body (image upload, base64 image, semantic map) [bytes]."
    )
    max_image_pixels: int = Field(40_000_000, gt=0, description="Largest decoded image (width x height) [px].")
    cors_origins: list[str] = Field(
        default_factory=list, description='Browser origins allowed to call the API, e.g. ["http://localhost:5173"].'
    )
    max_concurrent_plans: int = Field(2, ge=1, description="Plans (and perception runs) computed at once, off the loop.")
    stream_telemetry_hz: float = Field(
        5.0, gt=0, le=100, description="Most telemetry frames per second a WebSocket subscriber receives."
    )
    stream_queue_size: int = Field(
        256, ge=8, description="Messages queued for one WebSocket subscriber; a client this far behind is disconnected."
    )
    resume_interrupted: bool = Field(
        False, description="On start, resume emulated missions a restart interrupted (else they are marked interrupted)."
    )

    # --- security and bounds (issue 16) ----------------------------------
    # Who may call the service, and how much work one request may cause. Every limit an operator may
    # tune is here; the service answers a 4xx naming the setting when a request exceeds it.
    api_keys: list[ConfiguredKey] = Field(
        default_factory=list,
        description='Keys from the environment, JSON: [{"name": "ci", "role": "operator", "sha256": "<hex of '
        'sha256(token)>", "own_missions": false}]; `agenticswarm keys create` stores keys in the data directory.',
    )
    api_docs: Literal["viewer", "public", "off"] = Field(
        "viewer", description="/openapi.json, /docs and /redoc: viewer = need a key of any role when keys are "
        "configured (without keys the service serves loopback clients only); public = open to anyone; off = 404."
    )
    max_fleet_uavs: int = Field(64, ge=1, description="UAVs in one fleet.")
    max_map_objects: int = Field(2_000, ge=1, description="Objects in one semantic map.")
    max_polygon_points: int = Field(4_096, ge=3, description="Vertices of one object polygon.")
    max_leaf_tasks: int = Field(300, ge=1, description="Leaf tasks of one mission after grounding (or one insert).")
    max_instruction_chars: int = Field(
        4_000, ge=1, description="Characters of a mission instruction, in every input path (JSON, multipart, events)."
    )
    planning_deadline_s: float = Field(
        60.0, gt=0, description="Wall-clock limit of one planning request [s]; past it the request is a 503 and "
        "the work is told to stop (its result is discarded)."
    )
    planning_workers: Literal["process", "thread"] = Field(
        "process", description="Where POST /missions is planned: process = max_concurrent_plans worker processes "
        "(the event loop never waits for a planner's GIL; a request past its deadline or whose client hung up has "
        "its worker killed and replaced); thread = threads of the server process (tests, debugging)."
    )
    planning_nice: int = Field(
        10, ge=0, le=19, description="Planning worker processes run this much nicer than the server (Linux nice "
        "increment): on a busy machine the event loop (health checks, streams, 4xx answers) gets the CPU first; "
        "0 = the same priority."
    )
    worker_start_method: Literal["forkserver", "spawn"] = Field(
        "forkserver", description="How planning worker processes start: forkserver (planning modules imported "
        "once, shared by the workers) or spawn (each worker imports them itself)."
    )
    max_queued_plans: int = Field(
        4, ge=0, description="Planning requests that may wait for a slot; one more is a 429 with Retry-After."
    )
    max_concurrent_executions: int = Field(
        2, ge=1, description="Execution starts (context rebuild, resume) computed at once, on their own pool."
    )
    max_concurrent_renders: int = Field(2, ge=1, description="overlay.png renders at once, off the event loop.")
    stream_max_per_mission: int = Field(32, ge=1, description="WebSocket subscribers of one mission.")
    stream_max_per_key: int = Field(16, ge=1, description="WebSocket subscribers of one API key (or anonymous).")
    stream_ping_interval_s: float = Field(
        20.0, gt=0, description="WebSocket ping period [s]; a client that answers no ping within "
        "stream_ping_timeout_s is closed (a client that stops reading stops answering)."
    )
    stream_ping_timeout_s: float = Field(20.0, gt=0, description="Wait for a WebSocket pong [s].")
    shutdown_grace_s: float = Field(
        10.0, gt=0, description="SIGTERM: requests still open after this are cancelled, flying missions interrupted [s]."
    )
    audit_max_rows: int = Field(
        200_000, ge=1_000, description="Audit log rows kept in the store; the oldest are pruned beyond this."
    )

    # --- occupancy grid and safety --------------------------------------
    uav_radius_m: float = Field(0.3, ge=0, description="Largest UAV radius [m], part of obstacle inflation.")
    safety_margin_m: float = Field(0.3, ge=0, description="Extra clearance around obstacles [m].")
    planning_cell_m: float = Field(
        0.05, gt=0, description="Finest planning-grid cell [m]; coarsened further to stay within max_planning_cells."
    )
    max_planning_cells: int = Field(
        40_000, gt=0, description="Upper bound on planning-grid cells; the cell grows to respect it."
    )
    uncertain_cost: float = Field(
        1.0, ge=0, description="Extra relative cost of flying over uncertain cells (1.0 = twice as expensive)."
    )
    default_standoff_m: float = Field(
        2.0, ge=0, description="Approach radius [m] for targets that are obstacles, when a task gives none."
    )
    start_snap_m: float = Field(
        1.5, ge=0, description="A UAV or home inside an inflated obstacle is snapped to free space within this [m]."
    )

    # --- allocation (paper eq. J) ---------------------------------------
    weight_makespan: float = Field(20.0, ge=0, description="w_m: cost per second of makespan (in metres-equivalent).")
    balance_routes: bool = Field(
        True, description="Add squared route durations to the makespan term so work spreads over the whole fleet."
    )
    weight_route: float = Field(1.0, ge=0, description="w_r: cost per metre flown.")
    weight_reassign: float = Field(500.0, ge=0, description="w_a: cost per task moved to another UAV on replanning.")
    weight_unsatisfied: float = Field(1.0, ge=0, description="w_u: scales the drop penalties below.")
    penalty_required: int = Field(10_000_000, gt=0, description="Drop penalty of a required task.")
    penalty_optional_base: int = Field(2_000, gt=0, description="Drop penalty of an optional task, before priority.")
    penalty_optional_per_priority: int = Field(1_000, ge=0, description="Added drop penalty per priority level.")
    max_route_duration_s: float = Field(3_600.0, gt=0, description="Longest route any UAV may fly [s].")
    makespan_span_cost_max_tasks: int = Field(
        150,
        ge=0,
        description="Up to this many tasks makespan is a global span cost; above it a tightened cap (search stalls).",
    )
    solver_stop: Literal["count", "time"] = Field(
        "count",
        description="What ends a search: count = solution and iteration limits below (same inputs, same plan); "
        "time = solver_time_limit_s (results vary between runs).",
    )
    solver_solution_limit: int = Field(25, ge=1, description="OR-Tools solutions per search (solver_stop=count).")
    solver_pyvrp_iterations: int = Field(
        60, ge=1, description="PyVRP iterations per home group (solver_stop=count): the first solve and the last at the chosen "
        "makespan cap get this many, each cap step in between a quarter."
    )
    solver_safety_time_limit_s: float = Field(
        120.0, gt=0, description="Wall-time net behind the counts [s]; a search it ends defers work over_time_limit."
    )
    solver_group_tasks: int = Field(
        150, ge=10, description="Large instances: tasks per group of nearby UAV homes routed together by PyVRP."
    )
    solver_time_limit_s: float = Field(2.0, gt=0, description="Wall-time limit of one allocation [s] (solver_stop=time).")
    solver_time_per_task_s: float = Field(
        0.01, ge=0, description="Small problems stop earlier: limit = min(solver_time_limit_s, 0.1 + this x tasks)."
    )
    solver_metaheuristic: Literal["guided_local_search", "greedy_descent", "simulated_annealing", "tabu_search"] = (
        "guided_local_search"
    )
    solver_pyvrp_min_tasks: int = Field(
        1,
        ge=0,
        description="From this many tasks PyVRP routes the free tasks by home group under a makespan cap tightened "
        "step by step, and OR-Tools completes them under the full model (0 = never: OR-Tools with a makespan span cost).",
    )
    solver_pyvrp_share: float = Field(0.7, gt=0, lt=1, description="Share of the time limit PyVRP may use.")
    planner_idle_uavs: Literal["objective", "makespan", "off"] = Field(
        "makespan",
        description="A UAV idle in a first plan takes stretches of the longest route: makespan = wherever the flown "
        "makespan falls (more route); objective = only where route + w_m x makespan falls; off = never.",
    )
    solver_deterministic: bool = Field(
        False,
        description="Stop at the first local optimum (greedy descent) so equal inputs give equal plans.",
    )

    # --- routes ----------------------------------------------------------
    deconfliction: Literal["none", "altitude_layers", "separation_check"] = "none"
    altitude_layer_spacing_m: float = Field(2.0, gt=0)
    min_separation_m: float = Field(2.0, gt=0, description="Horizontal separation the separation check enforces [m].")

    # --- execution ---------------------------------------------------------
    emulator_step_s: float = Field(0.25, gt=0, description="Emulator time step [s]; motion inside a step is exact.")
    emulator_speedup: float = Field(
        0.0, ge=0, description="Simulated seconds per wall second; 0 runs as fast as possible."
    )
    telemetry_period_s: float = Field(1.0, gt=0, description="Telemetry sample period [s, mission time].")
    execution_chunk_s: float = Field(5.0, gt=0, description="Mission time the supervisor lets pass between live-event checks [s].")
    replan_time_limit_s: float = Field(0.2, gt=0, description="Wall-time limit of one residual allocation [s].")
    replan_stop: Literal["count", "time"] = Field(
        "time",
        description="What ends a residual allocation during a run: time = replan_time_limit_s (a live fleet waits "
        "for it, so latency comes first); count = the solution limit (reproducible, but seconds at scale).",
    )
    replan_metaheuristic: Literal["guided_local_search", "greedy_descent", "simulated_annealing", "tabu_search"] = (
        "greedy_descent"
    )
    max_mission_time_s: float = Field(7_200.0, gt=0, description="A run stops at this mission time [s].")

    # --- MAVSDK fleet backend ---------------------------------------------
    mavsdk_vehicles: dict[str, VehicleConnection] = Field(
        default_factory=dict, description='Per UAV id, e.g. {"BigDrone_1": {"url": "udpin://0.0.0.0:14541", '
        '"system_id": 2}}; an execution request may give its own.')
    mavsdk_sitl: Literal["none", "px4", "ardupilot"] = Field(
        "none", description="UAVs with no configured connection: the i-th UAV of the fleet is SITL instance i "
        "(px4: udpin://0.0.0.0:14540+i; ardupilot: tcpout://HOST:5760+10i), system id i+1.")
    mavsdk_sitl_host: str = Field("127.0.0.1", description="Host of the ArduPilot SITL instances.")
    mavsdk_connect_timeout_s: float = Field(10.0, gt=0, description="Gate 'connected': each vehicle heard [s].")
    mavsdk_health_timeout_s: float = Field(
        60.0, gt=0, description="Gate 'health': armable, global position and home OK (EKF and GPS) [s].")
    mavsdk_command_timeout_s: float = Field(6.0, gt=0, description="One command or mission transfer [s].")
    mavsdk_link_timeout_s: float = Field(
        2.0, gt=0, description="No message from a vehicle for this long: uav_failure (link lost) [s].")
    mavsdk_battery_low: float = Field(
        0.15, ge=0, le=1, description="A battery_update once below this fraction (an alarm: below a usual reserve).")
    mavsdk_battery_drop: float = Field(
        0.08, gt=0, le=1, description="A battery_update when the charge falls this much between two samples.")
    mavsdk_ending: Literal["land", "rtl"] = Field("land", description="Missions end with NAV_LAND at home, or RTL.")

    # --- perception --------------------------------------------------------
    perception_backend: Literal["classical", "sam3", "gdino_sam2"] = Field(
        "classical", description="classical = embedded CPU segmenter; sam3 / gdino_sam2 need the [models] extra."
    )
    perception_model_dir: Path | None = Field(
        None,
        description="Local weights: a Sam3Model directory for sam3; for gdino_sam2 a directory with "
        "grounding_dino/ and sam2/ inside. Never downloaded: loading is local-files only.",
    )
    perception_device: str = Field("auto", description="auto (cuda when present), cpu, cuda, cuda:1, ...")
    perception_score_threshold: float = Field(0.4, ge=0, le=1, description="Minimum instance score kept.")
    perception_mask_threshold: float = Field(0.5, ge=0, le=1, description="Mask probability threshold (models).")
    perception_find_threshold: float = Field(
        0.25, ge=0, le=1, description="Score threshold of targeted grounding (lower than the generic pass)."
    )
    perception_max_side_px: int = Field(
        1024, ge=64, description="The classical segmenter works at most at this image side [px]; masks come back full size."
    )
    perception_domain: Literal["auto", "render", "photo"] = Field(
        "auto", description="Which pixel model of the classical segmenter reads an image: auto = the gate decides "
        "(the project's renders -> render model, photographs and other styles -> photo model learned from real "
        "imagery), render or photo force one."
    )
    perception_max_full_side_px: int = Field(
        1536, ge=256, description="Images longer than this [px] are perceived on a downsampled copy (memory stays "
        "bounded whatever the size); the plan says so in its warnings."
    )

    # --- mission interpreter ---------------------------------------------
    interpreter_backend: Literal["rules", "llm", "hybrid"] = Field(
        "rules", description="rules = embedded deterministic parser; llm = an OpenAI-compatible chat endpoint; "
        "hybrid = the rules, and the endpoint only for the sentences they cannot place (its answer vetted by "
        "the rules' vocabulary; when it fails, the rules' error stands)."
    )
    llm_base_url: str = Field(
        "http://127.0.0.1:8080/v1", description="OpenAI-compatible API root (OpenAI, vLLM, Ollama, llama.cpp server)."
    )
    llm_model: str = Field("gpt-4o-mini", description="Model name sent with each request.")
    llm_api_key: SecretStr | None = Field(None, description="Bearer key; None for local servers that need none.")
    llm_timeout_s: float = Field(60.0, gt=0, description="Timeout of one HTTP request [s].")
    llm_max_retries: int = Field(
        2, ge=0, le=10, description="Extra attempts after an invalid answer (the error is fed back) or a failed call."
    )
    llm_structured_output: bool = Field(
        True, description="Ask for response_format json_schema; falls back to JSON in text when the server refuses."
    )
    llm_temperature: float = Field(0.0, ge=0, le=2)
    llm_max_tokens: int = Field(2048, gt=0, description="Completion token budget of one call.")
    capability_table_path: Path | None = Field(
        None, description="JSON file of extra (kind, target) -> capabilities rules, consulted before the built-in table."
    )
    grounding_near_m: float = Field(10.0, gt=0, description="'near the pond' keeps objects within this of it [m].")


@lru_cache(maxsize=1)
def get_settings() -> Settings:
    """The process-wide settings, read once from the environment."""
    return Settings()
