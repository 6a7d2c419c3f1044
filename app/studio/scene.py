"""The 3-D scene every browser tab shares: the arm, its gizmo, paths and the learned units.

All handles live on ``server.scene``, so every open tab sees the same scene. Handle setters
are thread-safe in viser; the methods here may be called from any thread.
"""

from __future__ import annotations

import colorsys
from collections.abc import Sequence

import numpy as np
import viser
from viser.extras import ViserUrdf

from app.arm.kinematics import Arm
from app.arm.meshes import visual_robot
from app.arm.workspace import SHIPPED, Placement, camera_view
from app.resources import miniarm_urdf
from app.studio.geometry import UnitGeometry, arrow_heads, cone_mesh, ellipsoid_mesh

#: Each kept demonstration is drawn in its own colour, by its place in the list; the
#: selected one at full strength, the others paler.
DEMO_COLORS = {"blue": (31, 119, 180), "orange": (255, 127, 14), "green": (44, 160, 44),
               "purple": (148, 103, 189), "brown": (140, 86, 75), "pink": (227, 119, 194),
               "olive": (188, 189, 34), "cyan": (23, 190, 207), "red": (214, 39, 40),
               "grey": (127, 127, 127)}
DEMO_COLOR = DEMO_COLORS["blue"]
OTHER_DEMO_PALENESS = 0.45  # share of white mixed into a demonstration that is not selected
RECORDING_COLOR = (225, 40, 40)
TRAIL_COLOR = (0, 150, 60)
MARKER_COLOR = (255, 140, 0)
ARROW_COLOR = (60, 60, 60)
WINNER_COLOR = np.array([255, 215, 0], dtype=np.uint8)
GHOST_COLOR = (150, 70, 210)  # the learned path moved by P_d (eq. 13)
UNREACHABLE_COLOR = (230, 20, 20)
UNIT_OPACITY, WINNER_OPACITY = 0.4, 0.9
WINNER_GROWTH = 1.6  # the winner's shell is drawn larger than its unit, to show round the tip
TRAIL_MAX = 1500  # points of the reproduction trail kept on screen
LINE_PX = 3.0
MIN_CAMERA_HEIGHT = 0.02  # metres above the floor (z = 0) a tab's camera is kept


def unit_colors(m: int) -> np.ndarray:
    """``m`` distinct soft colours round the hue circle, shape (m, 3) uint8."""
    rgb = [colorsys.hsv_to_rgb((0.58 + 0.618 * j) % 1.0, 0.7, 0.8) for j in range(m)]
    return (np.array(rgb).reshape(m, 3) * 255).astype(np.uint8)


def demo_color_name(index: int) -> str:
    """The name of the colour demonstration ``index`` (0-based) is drawn in."""
    return list(DEMO_COLORS)[index % len(DEMO_COLORS)]


def demo_color(index: int, selected: bool) -> np.ndarray:
    """Demonstration ``index``'s colour (3,) uint8: paler unless it is the ``selected`` one."""
    color = np.array(DEMO_COLORS[demo_color_name(index)], dtype=float)
    if not selected:
        color += OTHER_DEMO_PALENESS * (255.0 - color)
    return np.round(color).astype(np.uint8)


def polyline(points: np.ndarray) -> np.ndarray:
    """Segments (n - 1, 2, 3) joining consecutive points (n, 3)."""
    points = np.asarray(points, dtype=np.float32)
    return np.stack([points[:-1], points[1:]], axis=1)


def _display_order(arm: Arm, urdf, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """For the displayed robot's actuated joints ``names``: the index of each in the arm's
    ``q`` (-1 off the chain), and the value shown for those off it (0 clipped into their
    limits)."""
    index = np.array([arm.joint_names.index(n) if n in arm.joint_names else -1 for n in names],
                     dtype=int)
    others = np.zeros(len(names))
    for i, name in enumerate(names):
        limit = urdf.joint_map[name].limit
        if limit is not None and limit.lower is not None and limit.upper is not None:
            others[i] = min(max(0.0, limit.lower), limit.upper)
    return index, others


def keep_camera_above_floor(client: viser.ClientHandle) -> None:
    """Lift the tab's camera back above the floor whenever orbiting takes it below.

    Only once the camera has been above the floor: a tab reports its browser's default
    camera before the initial one arrives, and that one must not be corrected.
    """
    seen_above = False

    @client.camera.on_update
    def _(camera: viser.CameraHandle) -> None:
        nonlocal seen_above
        x, y, z = camera.position
        if z >= MIN_CAMERA_HEIGHT:
            seen_above = True
        elif seen_above:
            look_at = camera.look_at
            with client.atomic():
                camera.position = (x, y, MIN_CAMERA_HEIGHT)
                camera.look_at = look_at


class StudioScene:
    """Builds the scene and updates it.

    Parameters
    ----------
    server : viser.ViserServer
    arm : Arm
        Its home pose is shown first; its meshes are resolved by :mod:`app.arm.meshes`.
    placement : Placement
        Where the samples are drawn; the initial camera frames it with the arm.
    fast_render : bool
        No environment map and no shadows (software WebGL in tests is slow with them).
    """

    def __init__(self, server: viser.ViserServer, arm: Arm, placement: Placement = SHIPPED,
                 fast_render: bool = False):
        self.server = server
        self.arm = arm
        scene = server.scene
        scene.set_up_direction("+z")
        if fast_render:
            scene.configure_environment_map(None)
            scene.configure_default_lights(enabled=True, cast_shadow=False)
        scene.add_grid("/floor", width=1.0, height=1.0, plane="xy", cell_size=0.05,
                       section_size=0.25, shadow_opacity=0.2)
        visual = visual_robot(arm.path or miniarm_urdf(), arm.package_paths, arm.mesh_folder)
        self.replaced_meshes = visual.replaced
        self.robot = ViserUrdf(server, urdf_or_path=visual.urdf, root_node_name="/arm")
        self._joint_order, self._others = _display_order(arm, visual.urdf,
                                                         self.robot.get_actuated_joint_names())
        ee = arm.fk(arm.home)
        self.gizmo = scene.add_transform_controls(
            "/gizmo", scale=0.07, line_width=3.0, disable_rotations=True, depth_test=False,
            position=tuple(ee))
        self._demos = scene.add_line_segments("/teach/demos", points=np.zeros((1, 2, 3)),
                                              colors=DEMO_COLOR, thickness=LINE_PX - 1.5,
                                              thickness_units="screen", visible=False)
        self._recording = scene.add_line_segments(
            "/teach/recording", points=np.zeros((1, 2, 3)), colors=RECORDING_COLOR,
            thickness=LINE_PX + 1, thickness_units="screen", visible=False)
        self._trail = scene.add_line_segments("/play/trail", points=np.zeros((1, 2, 3)),
                                              colors=TRAIL_COLOR, thickness=LINE_PX + 3,
                                              thickness_units="screen", visible=False)
        self.place_handle = scene.add_transform_controls(
            "/place/handle", scale=0.04, line_width=2.0, disable_rotations=True,
            depth_test=False, visible=False)
        self._ghost = scene.add_line_segments("/place/ghost", points=np.zeros((1, 2, 3)),
                                              colors=GHOST_COLOR, thickness=LINE_PX,
                                              thickness_units="screen", visible=False)
        self._unreachable = scene.add_line_segments(
            "/place/unreachable", points=np.zeros((1, 2, 3)), colors=UNREACHABLE_COLOR,
            thickness=LINE_PX + 3, thickness_units="screen", visible=False)
        self._marker = scene.add_icosphere("/play/target", radius=0.012, color=MARKER_COLOR,
                                           cast_shadow=False, visible=False)
        self._units: viser.BatchedMeshHandle | None = None
        self._heads: viser.BatchedMeshHandle | None = None
        self._arrows: viser.LineSegmentsHandle | None = None
        self._winner_shell: viser.BatchedMeshHandle | None = None
        self._geometry: UnitGeometry | None = None
        self._colors = np.zeros((0, 3), dtype=np.uint8)
        self._winner: int | None = None
        self.show_arm(arm.home)
        fov = np.deg2rad(45.0)
        look_at, position = camera_view(arm, placement, fov)
        server.initial_camera.up = (0.0, 0.0, 1.0)
        server.initial_camera.fov = fov
        server.initial_camera.look_at = tuple(look_at)
        server.initial_camera.position = tuple(position)

    # -- the arm ------------------------------------------------------------------------
    def show_arm(self, q: np.ndarray, move_gizmo: bool = True) -> None:
        """Pose the arm at joint angles ``q`` (n,); the gizmo follows the end effector.

        Joints off the arm's chain (a gripper's fingers) stay where :func:`_display_order`
        put them."""
        q = np.asarray(q, dtype=float)
        cfg = self._others.copy()
        on_chain = self._joint_order >= 0
        cfg[on_chain] = q[self._joint_order[on_chain]]
        self.robot.update_cfg(cfg)
        if move_gizmo:
            self.gizmo.position = tuple(self.arm.fk(q))

    # -- paths --------------------------------------------------------------------------
    def show_demos(self, demos: Sequence[np.ndarray | None], active: int | None) -> None:
        """Draw the kept demonstrations (None: not drawn), each in its own colour
        (:func:`demo_color`), the active one stronger."""
        segments, colors = [], []
        for i, X in enumerate(demos):
            if X is None:
                continue
            seg = polyline(X)
            segments.append(seg)
            colors.append(np.broadcast_to(demo_color(i, i == active), seg.shape))
        if not segments:
            self._demos.visible = False
            return
        with self.server.atomic():
            self._demos.points = np.concatenate(segments)
            self._demos.colors = np.concatenate(colors)
            self._demos.visible = True

    def show_recording(self, points: np.ndarray | None) -> None:
        """Draw the recording in progress (None or fewer than 2 points hides it)."""
        self._show_line(self._recording, points)

    def show_trail(self, points: np.ndarray | None) -> None:
        """Draw the reproduced path so far (the last ``TRAIL_MAX`` points)."""
        self._show_line(self._trail, None if points is None else points[-TRAIL_MAX:])

    def _show_line(self, handle: viser.LineSegmentsHandle, points: np.ndarray | None) -> None:
        if points is None or len(points) < 2:
            handle.visible = False
            return
        with self.server.atomic():
            handle.points = polyline(points)
            handle.visible = True

    def show_place(self, anchor: np.ndarray | None) -> None:
        """Put the placement handle at ``anchor`` (3,) (None hides it)."""
        if anchor is None:
            self.place_handle.visible = False
            return
        with self.server.atomic():
            self.place_handle.position = tuple(np.asarray(anchor, dtype=float))
            self.place_handle.visible = True

    def show_ghost(self, paths: Sequence[np.ndarray], reachable: Sequence[np.ndarray] = ()
                   ) -> None:
        """Draw the moved copies of the learned paths (empty hides them), and in red every
        segment whose ends the arm cannot both reach (``reachable``: one mask per path)."""
        segments = [polyline(X) for X in paths if len(X) >= 2]
        if not segments:
            self._ghost.visible = self._unreachable.visible = False
            return
        out = [polyline(X)[~(ok[:-1] & ok[1:])] for X, ok in zip(paths, reachable, strict=False)
               if len(X) >= 2]
        out = [seg for seg in out if len(seg)]
        with self.server.atomic():
            self._ghost.points = np.concatenate(segments)
            self._ghost.visible = True
            if out:
                self._unreachable.points = np.concatenate(out)
            self._unreachable.visible = bool(out)

    @property
    def ghost_shown(self) -> bool:
        """Whether a moved copy of the learned path is drawn."""
        return bool(self._ghost.visible)

    @property
    def unreachable_shown(self) -> int:
        """How many segments of the moved path are marked out of reach (0: none)."""
        return len(self._unreachable.points) if self._unreachable.visible else 0

    def show_marker(self, point: np.ndarray | None) -> None:
        """Mark a pattern-space point outside the arm's reach (None hides the marker)."""
        if point is None:
            self._marker.visible = False
            return
        with self.server.atomic():
            self._marker.position = tuple(np.asarray(point, dtype=float))
            self._marker.visible = True

    # -- learned units ------------------------------------------------------------------
    def show_units(self, geometry: UnitGeometry | None) -> None:
        """Draw one ellipsoid and arrow per unit in batched meshes (None hides them)."""
        if geometry is None:
            self.highlight(None)
            for handle in (self._units, self._heads, self._arrows):
                if handle is not None:
                    handle.visible = False
            return
        m = len(geometry.centers)
        heads = arrow_heads(geometry)
        self._geometry = geometry
        with self.server.atomic():
            if self._units is None or len(self._colors) != m:
                self._create_units(geometry, heads)
            else:
                self._units.batched_positions = geometry.centers
                self._units.batched_wxyzs = geometry.wxyzs
                self._units.batched_scales = geometry.scales
                self._heads.batched_positions, self._heads.batched_wxyzs, \
                    self._heads.batched_scales = heads
                self._arrows.points = geometry.arrows.astype(np.float32)
            for handle in (self._units, self._heads, self._arrows):
                handle.visible = True
            if self._winner is not None:
                self._place_winner(self._winner)

    def _create_units(self, geometry: UnitGeometry, heads: tuple[np.ndarray, ...]) -> None:
        for handle in (self._units, self._heads, self._arrows, self._winner_shell):
            if handle is not None:
                handle.remove()
        m = len(geometry.centers)
        self._colors = unit_colors(m)
        self._winner = None
        vertices, faces = ellipsoid_mesh()
        scene = self.server.scene
        self._winner_shell = scene.add_batched_meshes_simple(
            "/model/winner", vertices, faces, batched_wxyzs=geometry.wxyzs[:1],
            batched_positions=geometry.centers[:1], batched_scales=geometry.scales[:1],
            batched_colors=WINNER_COLOR, batched_opacities=np.array([WINNER_OPACITY]),
            lod="off", cast_shadow=False, receive_shadow=False, visible=False)
        self._units = scene.add_batched_meshes_simple(
            "/model/units", vertices, faces, batched_wxyzs=geometry.wxyzs,
            batched_positions=geometry.centers, batched_scales=geometry.scales,
            batched_colors=self._colors, batched_opacities=np.full(m, UNIT_OPACITY),
            lod="off", cast_shadow=False, receive_shadow=False)
        cone_vertices, cone_faces = cone_mesh()
        self._heads = scene.add_batched_meshes_simple(
            "/model/heads", cone_vertices, cone_faces, batched_wxyzs=heads[1],
            batched_positions=heads[0], batched_scales=heads[2], batched_colors=ARROW_COLOR,
            lod="off", cast_shadow=False, receive_shadow=False)
        self._arrows = scene.add_line_segments(
            "/model/arrows", points=geometry.arrows.astype(np.float32), colors=ARROW_COLOR,
            thickness=2.0, thickness_units="screen")

    @property
    def units_shown(self) -> int:
        """How many unit ellipsoids are drawn (0: none)."""
        units = self._units
        return 0 if units is None or not units.visible else len(self._colors)

    @property
    def unit_centers(self) -> np.ndarray | None:
        """Centres of the ellipsoids last drawn, shape (m, 3) (None before any)."""
        return None if self._geometry is None else self._geometry.centers.copy()

    @property
    def winner_shown(self) -> bool:
        """Whether the winner's highlight is on screen."""
        shell = self._winner_shell
        return shell is not None and bool(shell.visible) and self.units_shown > 0

    @property
    def winner(self) -> int | None:
        """The highlighted unit, if any."""
        return self._winner

    @property
    def demo_segments(self) -> int:
        """How many segments of demonstrations are drawn (0: none)."""
        return len(self._demos.points) if self._demos.visible else 0

    @property
    def demo_colors_shown(self) -> set[tuple[int, int, int]]:
        """The colours the drawn demonstrations' segments have (empty: none drawn)."""
        if not self._demos.visible:
            return set()
        return {tuple(int(v) for v in c) for c in np.asarray(self._demos.colors).reshape(-1, 3)}

    @property
    def trail_shown(self) -> bool:
        """Whether a reproduction trail is on screen."""
        return bool(self._trail.visible)

    @property
    def marker_shown(self) -> bool:
        """Whether the out-of-reach target marker is on screen."""
        return bool(self._marker.visible)

    def highlight(self, winner: int | None) -> None:
        """Mark the winning unit of the last reproduction step (None: no highlight).

        The winner is a separate one-instance shell moved onto the unit: the units' own
        colours and opacities never change while playing, since changing them makes the
        browser rebuild the whole batched mesh, which at playback rates never gets drawn.
        """
        if winner is not None and not 0 <= winner < len(self._colors):
            winner = None  # a unit not drawn (a skill's step names none)
        if self._winner_shell is None or winner == self._winner:
            return
        if winner is None:
            self._winner_shell.visible = False
        else:
            self._place_winner(winner)
        self._winner = winner

    def _place_winner(self, winner: int) -> None:
        geometry, shell = self._geometry, self._winner_shell
        with self.server.atomic():
            shell.batched_positions = geometry.centers[winner:winner + 1]
            shell.batched_wxyzs = geometry.wxyzs[winner:winner + 1]
            shell.batched_scales = WINNER_GROWTH * geometry.scales[winner:winner + 1]
            shell.visible = True
