"""Courses: chains of tunnel blocks of rising difficulty joined by short transition passages.

Layout along the course, z up, units metres, the entry mouth at the local origin with its floor
at z = 0 and the course heading +x:

    entry passage | lead-in | block 1 | passage | block 2 | ... | block n | lead-out | exit passage

A block is a straight, possibly sloped (pitch) segment of one cross-section. A passage blends the
cross-sections of its two neighbours ray by ray (both are star-shaped about their centers), turns
the heading (yaw curvature) and changes the slope, so the pathway is closed and has no step.
The entry and exit passages are flat and level; the lead-in and lead-out ramp the slope.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np
import trimesh

from . import difficulty as dif
from .centerline import Centerline, integrate_centerline
from .mesh import build_apron, build_mesh, ring_vertices
from .options import CourseOptions
from .pieces import ConvexPiece, build_pieces, quad_skew
from .profiles import Profile
from .registry import TUNNEL_CLASSES, check_tunnel_class, profile_type


@dataclass
class Labels:
    """Per centerline point: tunnel class index (into TUNNEL_CLASSES; the paper's c is index + 1), difficulty, block."""

    class_index: np.ndarray
    difficulty: np.ndarray
    block_index: np.ndarray  # -1 on passages


@dataclass
class Course:
    """One generated course: inner mesh, convex pieces, centerline, labels and block parameters."""

    tunnel_class: str
    seed: int
    band: str | None
    difficulty: float | None
    params: list[dict]
    mesh: trimesh.Trimesh
    pieces: list[ConvexPiece]
    centerline: Centerline
    labels: Labels
    floor_height: np.ndarray
    ceiling_height: np.ndarray
    rings: np.ndarray = field(repr=False)
    profiles: list[Profile] = field(repr=False)
    # (name, s_start, s_end) [m] of every section in course order: "entry", "lead_in", "block 1", "passage 1-2",
    # ..., "lead_out", "exit" (joined courses: "entry", "block k", "exit"); squid.eval reports where trials end
    sections: list[tuple[str, float, float]] = field(default_factory=list, repr=False)
    # the level floor past the exit (CourseOptions.exit_apron; None when 0): part of what sensors see, not a wall
    apron: trimesh.Trimesh | None = field(default=None, repr=False)

    @property
    def sensing_mesh(self) -> trimesh.Trimesh:
        """Return the inner surface plus the floor apron past the exit: the surface ray casts see (m)."""
        return self.mesh if self.apron is None else trimesh.util.concatenate([self.mesh, self.apron])

    @property
    def class_index(self) -> int:
        """Return the tunnel class index in TUNNEL_CLASSES."""
        return TUNNEL_CLASSES.index(self.tunnel_class)

    @property
    def length(self) -> float:
        """Return the course length along the centerline (m)."""
        return float(self.centerline.s[-1])

    @property
    def entry(self) -> np.ndarray:
        """Return the entry point (3,) on the floor datum (m); the env origin."""
        return self.centerline.points[0].copy()

    @property
    def exit(self) -> np.ndarray:
        """Return the exit point (3,) on the floor datum (m)."""
        return self.centerline.points[-1].copy()

    def section_at(self, s: float) -> str:
        """Return the name of the section that holds distance ``s`` (m) along the course (clamped to its ends)."""
        if not self.sections:
            raise ValueError("this course has no section bounds (built before Course.sections existed)")
        for name, _, s1 in self.sections:
            if s < s1:
                return name
        return self.sections[-1][0]

    def metadata(self) -> dict:
        """Return the course's description (class, seed, blocks, lengths, counts) as a dict."""
        return {
            "tunnel_class": self.tunnel_class,
            "class_index": self.class_index,
            "seed": self.seed,
            "band": self.band,
            "difficulty": self.difficulty,
            "length_m": self.length,
            "entry": self.entry.tolist(),
            "exit": self.exit.tolist(),
            "blocks": self.params,
            "triangles": int(len(self.mesh.faces)),
            "pieces": len(self.pieces),
            "boxes": int(sum(p.is_box for p in self.pieces)),
        }

    def to_json(self, centerline: bool = False) -> str:
        """Return the metadata as JSON, with the centerline and heights if ``centerline``."""
        data = self.metadata()
        if centerline:
            data["centerline"] = self.centerline.to_dict()
            data["floor_height"] = self.floor_height.tolist()
            data["ceiling_height"] = self.ceiling_height.tolist()
            data["labels"] = {k: getattr(self.labels, k).tolist() for k in ("class_index", "difficulty", "block_index")}
        return json.dumps(data)


def block_difficulties(difficulty: float, num_blocks: int, rng: np.random.Generator, floor: float = 0.0) -> np.ndarray:
    """Draw rising block difficulties: block k uniformly in d (f + (1 - f) [k / n, (k + 1) / n]), f = ``floor``.

    The draws do not depend on ``floor`` (it only rescales them), so a course keeps its other parameters.
    """
    k = np.arange(num_blocks)
    return difficulty * (floor + (1.0 - floor) * (k + rng.uniform(0.0, 1.0, size=num_blocks)) / num_blocks)


def make_course(
    tunnel_class: str,
    difficulty: float | None = None,
    band: str | None = None,
    seed: int = 0,
    num_blocks: int = 6,
    options: CourseOptions | None = None,
    block_params: list[dict] | None = None,
) -> Course:
    """Generate a course of ``num_blocks`` blocks from (class, difficulty or band, seed).

    ``difficulty`` (Table I scale, 0..difficulty.DIFFICULTY_MAX[class]) is the hardest block's
    upper bound for training; ``band`` ("low", "medium", "high") draws every block from Table II
    for evaluation. With neither, the course spans the class's whole training range.
    ``block_params`` (one dict of profile parameters per block) samples nothing: see
    ``make_fixed_course``; the block count is then ``len(block_params)``.
    """
    if block_params is not None:
        if difficulty is not None or band is not None:
            raise ValueError("block_params fixes every block: give no difficulty or band with it")
        return make_fixed_course(tunnel_class, block_params, seed=seed, options=options)
    check_tunnel_class(tunnel_class)
    opt = (options or CourseOptions()).check()
    if difficulty is not None and band is not None:
        raise ValueError(f"give difficulty={difficulty!r} or band={band!r}, not both")
    if not isinstance(num_blocks, (int, np.integer)) or not 1 <= num_blocks <= 64:
        raise ValueError(f"num_blocks={num_blocks!r} is outside the allowed range [1, 64]")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed={seed!r} must be an integer >= 0")
    rng = np.random.default_rng([int(seed), TUNNEL_CLASSES.index(tunnel_class)])
    approach = None
    if band is not None:
        profiles = dif.sample_band_profiles(tunnel_class, band, num_blocks, rng, opt)
        approach = dif.approach_profile(profiles[0]) if opt.band_approach else None
    else:
        top = dif.DIFFICULTY_MAX[tunnel_class] if difficulty is None else dif.check_difficulty(tunnel_class, difficulty)
        profiles = [dif.profile_from_difficulty(tunnel_class, d, rng, opt)
                    for d in block_difficulties(top, num_blocks, rng, opt.block_floor)]
        approach = dif.approach_profile(profiles[0]) if opt.training_approach else None
    pitches = np.deg2rad(rng.uniform(-opt.slope_max_deg, opt.slope_max_deg, size=num_blocks))
    turns = np.deg2rad(rng.uniform(-opt.turn_max_deg, opt.turn_max_deg, size=max(num_blocks - 1, 0)))
    return _assemble(tunnel_class, profiles, pitches, turns, opt, seed, band, difficulty, approach=approach)


def make_fixed_course(
    tunnel_class: str,
    block_params: list[dict],
    seed: int = 0,
    slopes_deg: list[float] | None = None,
    turns_deg: list[float] | None = None,
    joined: bool | None = None,
    options: CourseOptions | None = None,
    approach: bool = False,
) -> Course:
    """Build a course whose blocks have the given cross-section parameters: nothing is sampled.

    ``block_params[k]`` holds block k's profile parameters (e.g. ``{"radius": 0.20}``, ``{"edge": 0.60,
    "rotation_deg": 40.0}``, ``{"gap_width": 0.50}``; a triangle given by ``l`` gets the edge
    ``options.triangle_edge_per_l * l``, one given by ``edge`` keeps that edge). Blocks are straight and level
    unless ``slopes_deg`` (one pitch per block) or ``turns_deg`` (one yaw change per joint) say otherwise.
    ``joined`` (default: True when every block has the same cross-section and there is no slope or turn) lays
    the blocks end to end like the real testbed's modular segments: entry | block 1 | ... | block n | exit, no
    passages; otherwise blocks are joined by the usual blending passages and lead-in/out. ``seed`` is recorded.
    ``approach`` starts the course as a band course starts: the entry at the class's easiest cross-section (with
    block 1's rotation or flip) and a lead-in tapering into block 1, also when ``joined`` (then entry | lead-in |
    block 1 | ... | exit: a tunnel mouth after an easy approach instead of a spawn inside block 1's section).
    """
    check_tunnel_class(tunnel_class)
    opt = (options or CourseOptions()).check()
    if isinstance(block_params, dict) or not 1 <= len(block_params) <= 64:
        raise ValueError(f"block_params must be a list of 1..64 dicts (one per block), got {block_params!r}")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed={seed!r} must be an integer >= 0")
    n = len(block_params)
    profiles = [_fixed_profile(tunnel_class, k, p, opt) for k, p in enumerate(block_params)]
    pitches = _fixed_angles("slopes_deg", slopes_deg, n, opt.slope_max_deg)
    turns = _fixed_angles("turns_deg", turns_deg, max(n - 1, 0), opt.turn_max_deg)
    uniform = all(p == profiles[0] for p in profiles) and not pitches.any() and not turns.any()
    joined = uniform if joined is None else bool(joined)
    if joined and not uniform:
        raise ValueError("joined=True lays blocks end to end, which needs one cross-section for every block and no "
                         "slope or turn; use joined=False (blending passages) for these block_params")
    return _assemble(tunnel_class, profiles, pitches, turns, opt, seed, None, None, joined=joined,
                     approach=dif.approach_profile(profiles[0]) if approach else None)


def _fixed_profile(tunnel_class: str, k: int, params: dict, opt: CourseOptions) -> Profile:
    """Return block k's profile from its explicit parameters, or raise ValueError naming the block."""
    if not isinstance(params, dict):
        raise ValueError(f"block_params[{k}]={params!r} must be a dict of profile parameters")
    cls = profile_type(tunnel_class)
    try:
        return cls.from_params(params, opt)  # the class's reading of opt (a triangle given by l: its edge per l)
    except TypeError as e:
        fields = list(cls.__dataclass_fields__)
        raise ValueError(f"block_params[{k}]={params!r}: {e}; allowed keys for {tunnel_class}: {fields}") from e


def _fixed_angles(name: str, values, count: int, limit: float) -> np.ndarray:
    """Return ``count`` angles (rad) from degrees (zeros when None), or raise ValueError on a bad length or value."""
    if values is None:
        return np.zeros(count)
    values = np.asarray(values, dtype=float)
    if values.shape != (count,):
        raise ValueError(f"{name} needs {count} values, got {values.tolist()!r}")
    if not np.all(np.isfinite(values)) or np.any(np.abs(values) > limit):
        raise ValueError(f"{name}={values.tolist()!r} is outside the allowed range [-{limit}, {limit}] "
                         "(CourseOptions.slope_max_deg / turn_max_deg)")
    return np.deg2rad(values)


def _sections(profiles, pitches, turns, opt, joined: bool = False, approach: bool = False):
    """Return the course sections as (kind, length, segments, pitch0, pitch1, turn, k0, k1).

    k0, k1 index the profiles the section blends between. With ``approach`` profile 0 is the approach
    cross-section (entry and the start of the lead-in) and block k uses profile k + 1.
    """
    o = int(approach)
    n = len(profiles) - o
    if joined:  # modular segments end to end (one cross-section, level, straight): no passages
        out = [("entry", opt.entry_length, 1, 0.0, 0.0, 0.0, 0, 0)]
        if o:  # the approach's entry tapers into the first segment
            out.append(("lead_in", opt.lead_length, opt.passage_segments, 0.0, 0.0, 0.0, 0, o))
        out += [("block", opt.block_length, 1, 0.0, 0.0, 0.0, k + o, k + o) for k in range(n)]
        return out + [("exit", opt.exit_length, 1, 0.0, 0.0, 0.0, n - 1 + o, n - 1 + o)]
    out = [("entry", opt.entry_length, 1, 0.0, 0.0, 0.0, 0, 0),
           ("lead_in", opt.lead_length, opt.passage_segments, 0.0, pitches[0], 0.0, 0, o)]
    for k in range(n):
        out.append(("block", opt.block_length, 1, pitches[k], pitches[k], 0.0, k + o, k + o))
        if k + 1 < n:
            out.append(("passage", opt.passage_length, opt.passage_segments, pitches[k], pitches[k + 1], turns[k],
                        k + o, k + 1 + o))
    out.append(("lead_out", opt.lead_length, opt.passage_segments, pitches[-1], 0.0, 0.0, n - 1 + o, n - 1 + o))
    out.append(("exit", opt.exit_length, 1, 0.0, 0.0, 0.0, n - 1 + o, n - 1 + o))
    return out


def ring_angles(profiles: list[Profile], base: int) -> np.ndarray:
    """Return the sorted ring ray angles (rad): straight down/up, every corner, then a base fan."""
    corners = np.concatenate([[-math.pi / 2, math.pi / 2]] + [p.corner_angles() for p in profiles])
    corners = np.mod(corners + math.pi, 2 * math.pi) - math.pi
    kept: list[float] = []
    for a in corners:  # exact corners first, so no corner of any block is cut off
        if all(abs(_wrap(a - b)) > 1e-4 for b in kept):
            kept.append(float(a))
    for a in np.linspace(-math.pi, math.pi, base, endpoint=False):
        if all(abs(_wrap(a - b)) > math.radians(3.0) for b in kept):
            kept.append(float(a))
    return np.sort(np.array(kept))


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _assemble(tunnel_class, profiles, pitches, turns, opt, seed, band, difficulty, joined=False,
              approach: Profile | None = None) -> Course:
    blocks = profiles
    o = int(approach is not None)
    profiles = ([approach] if o else []) + list(blocks)  # ring profiles; blocks are profiles[o:]
    angles = ring_angles(profiles, opt.base_angles)
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    centers = np.array([p.center() for p in profiles])  # (n, 2)
    radii = np.array([p.radial(angles) for p in profiles])  # (n, K)
    block_d = np.array([dif.difficulty_of(p) for p in profiles])
    sections = _sections(profiles, pitches, turns, opt, joined, approach=bool(o))
    swept = _sweep(sections, centers, radii, directions)
    cut = _cut_by_skew(sections, swept[0], swept[1][4], opt)
    if cut != sections:  # sweep again only where a passage got more segments
        sections, swept = cut, _sweep(cut, centers, radii, directions)
    rings, (s, blend, k0s, k1s, sec_ids, kinds, starts, centerline) = swept
    _check_rings_advance(rings, centerline, opt)
    i_down, i_up = int(np.argmin(np.abs(angles + math.pi / 2))), int(np.argmin(np.abs(angles - math.pi / 2)))
    is_block = np.array([kinds[i] == "block" for i in sec_ids])
    labels = Labels(
        class_index=np.full(len(s), TUNNEL_CLASSES.index(tunnel_class), dtype=np.int64),
        difficulty=(1 - blend) * block_d[k0s] + blend * block_d[k1s],
        block_index=np.where(is_block, k0s - o, -1),
    )
    params = []
    for k, p in enumerate(blocks):
        sec = next(i for i, sc in enumerate(sections) if sc[0] == "block" and sc[6] == k + o)
        params.append({"block": k, "tunnel_class": tunnel_class, **p.params(), "difficulty": float(block_d[k + o]),
                       "band": dif.band_of(tunnel_class, block_d[k + o]), "slope_deg": float(np.degrees(pitches[k])),
                       "turn_after_deg": float(np.degrees(turns[k])) if k < len(turns) else 0.0,
                       "s_start": float(starts[sec]), "s_end": float(starts[sec + 1])})
    return Course(
        tunnel_class=tunnel_class, seed=int(seed), band=band,
        difficulty=None if difficulty is None else float(difficulty), params=params,
        mesh=build_mesh(rings), pieces=build_pieces(rings, opt.wall_thickness), centerline=centerline,
        labels=labels, floor_height=rings[:, i_down, 2].copy(), ceiling_height=rings[:, i_up, 2].copy(),
        rings=rings, profiles=list(blocks), sections=_section_bounds(sections, starts, o),
        apron=_apron(centerline.points[-1], centerline.tangents[-1], opt),
    )


def _apron(exit_floor: np.ndarray, tangent: np.ndarray, opt: CourseOptions) -> trimesh.Trimesh | None:
    """Return the floor apron past the exit, level at the exit's floor datum (the walking floor; the gap's shelf
    edges, above its trench), or None."""
    return build_apron(exit_floor, tangent, opt.exit_apron, opt.apron_half_width) if opt.exit_apron > 0 else None


def _section_bounds(sections, starts, o: int) -> list[tuple[str, float, float]]:
    """Name each section (blocks and passages counted from 1) with its [s_start, s_end] along the course (m)."""
    out = []
    for i, sec in enumerate(sections):
        kind, k0, k1 = sec[0], sec[6] - o + 1, sec[7] - o + 1
        name = f"block {k0}" if kind == "block" else f"passage {k0}-{k1}" if kind == "passage" else kind
        out.append((name, float(starts[i]), float(starts[i + 1])))
    return out


def _sweep(sections, centers, radii, directions):
    """Sweep the blended cross-sections along the course's sections; return the rings (M, K, 3) and their
    bookkeeping (s, blend, k0s, k1s, sec_ids, kinds, starts, centerline)."""
    # the first ring of every section is the last ring of the one before
    s_list, blend, k0s, k1s, kinds, sec_ids = [0.0], [0.0], [0], [0], [], [0]
    s0 = 0.0
    for sid, (kind, length, segs, _, _, _, k0, k1) in enumerate(sections):
        for f in np.linspace(0.0, 1.0, segs + 1)[1:]:
            s_list.append(s0 + f * length)
            blend.append(f)
            k0s.append(k0)
            k1s.append(k1)
            sec_ids.append(sid)
        kinds.append(kind)
        s0 += length
    s = np.array(s_list)
    blend, k0s, k1s, sec_ids = np.array(blend), np.array(k0s), np.array(k1s), np.array(sec_ids)
    starts = np.cumsum([0.0] + [sec[1] for sec in sections])
    pitch_fn, yaw_fn = _angle_functions(sections, starts)
    centerline = integrate_centerline(s, pitch_fn, yaw_fn)
    w = blend[:, None]
    uv_center = (1 - w) * centers[k0s] + w * centers[k1s]
    uv_radius = (1 - w) * radii[k0s] + w * radii[k1s]
    uv = uv_center[:, None, :] + uv_radius[..., None] * directions[None]
    rings = ring_vertices(centerline.points, centerline.lateral, centerline.up, uv)
    return rings, (s, blend, k0s, k1s, sec_ids, kinds, starts, centerline)


def _cut_by_skew(sections, rings, sec_ids, opt):
    """Return ``sections`` with more segments where a blending section's wall quads are further than
    ``opt.passage_max_skew`` from parallelograms (twisted or tapered). The skew scales with a segment's share
    of the blend, so the count grows by the skew's ratio to the limit (at most ``opt.passage_segments_max``).
    Blocks are prisms: their quads are rectangles."""
    skew = quad_skew(rings).max(axis=1)  # per ring interval j -> j + 1, which belongs to section sec_ids[j + 1]
    out = []
    for sid, sec in enumerate(sections):
        worst = float(skew[sec_ids[1:] == sid].max(initial=0.0))
        segs = sec[2]
        if sec[0] in ("lead_in", "passage", "lead_out") and worst > opt.passage_max_skew:
            segs = min(max(segs, math.ceil(segs * worst / opt.passage_max_skew)), max(opt.passage_segments_max, segs))
        out.append((sec[0], sec[1], segs) + tuple(sec[3:]))
    return out


def _check_rings_advance(rings, centerline, opt) -> None:
    """Raise ValueError if a bend is so tight that the wall on its inside folds over itself."""
    step_dir = centerline.points[1:] - centerline.points[:-1]
    step_dir /= np.linalg.norm(step_dir, axis=1, keepdims=True)
    advance = np.einsum("jkc,jc->jk", rings[1:] - rings[:-1], step_dir)
    if advance.min() <= 0.0:
        raise ValueError(
            f"CourseOptions.turn_max_deg={opt.turn_max_deg!r} with passage_length={opt.passage_length!r} m and "
            f"passage_segments={opt.passage_segments!r} folds the inner wall of a bend; allowed: a turn per "
            "segment with half-width * tan(turn) < segment length"
        )


def _angle_functions(sections, starts):
    """Return pitch(s) and yaw(s) (rad): pitch linear within sections, yaw turning in passages."""
    knots_s = np.asarray(starts)
    pitch_knots = [sections[0][3]] + [sec[4] for sec in sections]
    yaw_knots = np.concatenate([[0.0], np.cumsum([sec[5] for sec in sections])])

    def pitch_fn(s):
        return np.interp(s, knots_s, pitch_knots)

    def yaw_fn(s):
        return np.interp(s, knots_s, yaw_knots)

    return pitch_fn, yaw_fn
