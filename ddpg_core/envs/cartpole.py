"""A cart-pole simulated with pymunk, with a continuous force on the cart."""

from __future__ import annotations

import math
from typing import Any, ClassVar, Literal

import gymnasium as gym
import numpy as np
import pymunk
from gymnasium import spaces

Task = Literal["balance", "swingup"]


class CartPoleEnv(gym.Env):
    """
    ## Description

    A pole is hinged to a cart that slides without friction on a horizontal track. A
    continuous horizontal force on the cart is the only control. The physics is simulated by
    pymunk: a cart body held on the track by a `GrooveJoint` to the static body, a pole body
    (a uniform rod) joined to the cart by a `PivotJoint`, and gravity. Nothing else acts.

    One class, two tasks, chosen by `task`:

    - `"balance"` (`ddpg_core/CartPoleBalance-v0`): the pole starts nearly upright; keep it up
      and keep the cart on the track. This is the classic cart-pole with a continuous action.
    - `"swingup"` (`ddpg_core/CartPoleSwingUp-v0`): the pole starts hanging down; swing it up
      and hold it upright over the centre of the track. The pole needs several swings to gain
      enough energy, so a greedy "push towards up" policy fails.

    Angles: `theta` is the pole's angle from upright, positive when the pole leans towards
    +x (clockwise on screen), so the pole's tip is at `(x + L sin(theta), L cos(theta))` with
    the pivot at `(x, 0)`. `theta = 0` is upright, `theta = +-pi` hangs down.

    ## Action Space

    A `ndarray` of shape `(1,)`, the force on the cart as a fraction of `force_mag`
    (actions outside are clipped):

    | Num | Action                    | Min  | Max |
    |-----|---------------------------|------|-----|
    | 0   | force / force_mag (+x)    | -1.0 | 1.0 |

    ## Observation Space

    A `float32` `ndarray` of shape `(5,)`, each quantity divided by a typical size so that
    all five are of order 1 (`observe`; a network's inputs then need no normalisation):

    | Num | Observation                                | Min  | Max |
    |-----|--------------------------------------------|------|-----|
    | 0   | cart position x / 2.4 m                    | -R   | R   |
    | 1   | cart velocity x_dot / 2 m/s                | -Inf | Inf |
    | 2   | cos(theta)                                 | -1.0 | 1.0 |
    | 3   | sin(theta)                                 | -1.0 | 1.0 |
    | 4   | pole angular velocity theta_dot / 3 rad/s  | -Inf | Inf |

    R is the rails' half-length over 2.4 m: 2 for balance, 1 for swing-up. The angle is given
    as (cos, sin) so the observation is continuous as the pole turns over. `state` gives the
    physical `(x, x_dot, theta, theta_dot)` with theta in [-pi, pi).

    ## Rewards

    - balance: `r = 1 - (x / x_threshold)^2 / 2 - (theta / theta_threshold)^2 / 2` on every
      step that does not terminate, 0 on the one that does: 1 upright in the centre, 1/2 at
      either limit (0 at both), and nothing for failing. Like CartPole-v1's +1 per step it
      pays for staying up, and its slopes say where "up" is best: centred, pole vertical.
      An episode's return is at most 500.
    - swingup: `r = (1 + cos(theta)) / 2 * (1 - (x / x_threshold)^2 / 2) - 0.01 * a^2`,
      where `a` is the clipped action: "how upright" (0 hanging, 1 upright) times "how
      centred" (1 at the centre, 1/2 at a track end) minus a small cost on effort.
      Every reward lies in [-0.01, 1]; an episode's return is at most 500.

    ## Starting State

    - balance: the cart anywhere in the middle of the track, moving, the pole nearly
      upright: x ~ U(-1, 1) m, x_dot ~ U(-0.5, 0.5) m/s, theta and theta_dot ~ U(-0.05, 0.05).
      (CartPole-v1 starts every episode within 5 cm of the centre, at rest: a learner then
      never sees the cart off centre until its policy has already drifted there, and
      learns to bring it back only slowly. Starting anywhere in the middle shows it from the
      first episode; a good policy centres the cart and holds it.)
    - swingup: `(x, x_dot, theta, theta_dot)` ~ U(-0.05, 0.05) each, plus pi on theta
      (hanging down).

    ## Episode End

    - Termination (balance only): `|theta| > 12 degrees` or `|x| > x_threshold` (2.4 m).
      The balance track is built long enough (+-4.8 m) that the cart always terminates before
      it reaches the end.
    - Termination (swingup): never. The track ends at `+-x_threshold`: the cart stops there,
      as a real cart would on its end stops (the groove joint's limits; physics, not a rule).
    - Truncation: 500 steps (20 s), by the `TimeLimit` that `gymnasium.make` adds from the
      registration.

    ## Time step

    The force is held for 0.04 s per step (25 Hz control, as MuJoCo's InvertedPendulum),
    over 8 pymunk steps of 5 ms. CartPole-v1 acts every 0.02 s; at 0.04 s a discount of
    0.99 looks 4 s ahead instead of 2 s, long enough to see a drifting cart reach the end
    of the track.

    ## Arguments

    ```python
    gymnasium.make("ddpg_core/CartPoleSwingUp-v0", force_mag=10.0, render_mode="rgb_array")
    ```

    - `task`: `"balance"` or `"swingup"` (set by each registered id).
    - `force_mag`: the largest force on the cart, in newtons (default 10).
    - `render_mode`: `None` or `"rgb_array"` (a 300 x 400 RGB frame drawn with Pillow).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 25}

    gravity = 9.81  # m/s^2
    cart_mass = 1.0  # kg
    pole_mass = 0.1  # kg, a uniform rod
    pole_length = 1.0  # m, pivot to tip
    x_threshold = 2.4  # m: balance terminates past it; the swing-up track ends there
    theta_threshold = math.radians(12)  # balance terminates past it
    dt = 0.04  # s per step (25 Hz control)
    substeps = 8  # pymunk steps per control step (5 ms each)
    obs_scales = (x_threshold, 2.0, 3.0)  # x, x_dot, theta_dot are observed over these
    action_cost = 0.01  # swingup reward: cost per unit of squared action

    screen_width, screen_height = 400, 300

    def __init__(
        self, task: Task = "balance", force_mag: float = 10.0, render_mode: str | None = None
    ) -> None:
        if task not in ("balance", "swingup"):
            raise ValueError(f"task must be 'balance' or 'swingup'; got {task!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array'; got {render_mode!r}")
        self.task = task
        self.force_mag = float(force_mag)
        self.render_mode = render_mode
        # the rails' half-length: physical end stops for swingup, out of reach for balance
        self.track_half_length = self.x_threshold * (1.0 if task == "swingup" else 2.0)

        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        reach = self.track_half_length / self.obs_scales[0]
        high = np.array([reach, np.inf, 1.0, 1.0, np.inf], dtype=np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)

        self.state = (0.0, 0.0, 0.0 if task == "balance" else math.pi, 0.0)

    # ---- physics -------------------------------------------------------------------------

    @property
    def state(self) -> tuple[float, float, float, float]:
        """`(x, x_dot, theta, theta_dot)`, theta in [-pi, pi), 0 upright, + leans to +x."""
        theta = (math.pi - self._pole.angle) % (2 * math.pi) - math.pi  # pymunk angle = -theta
        return (
            self._cart.position.x,
            self._cart.velocity.x,
            theta,
            -self._pole.angular_velocity,
        )

    @state.setter
    def state(self, value: tuple[float, float, float, float]) -> None:
        """Place the cart and pole (a fresh pymunk space, so no solver state carries over)."""
        x, x_dot, theta, theta_dot = (float(v) for v in value)
        half = self.pole_length / 2
        sin, cos = math.sin(theta), math.cos(theta)

        cart = pymunk.Body(self.cart_mass, math.inf)  # infinite moment: the cart never tilts
        cart.position = (x, 0.0)
        cart.velocity = (x_dot, 0.0)

        pole = pymunk.Body(self.pole_mass, self.pole_mass * self.pole_length**2 / 12)
        pole.angle = -theta  # pymunk measures angles counter-clockwise
        pole.angular_velocity = -theta_dot
        pole.position = (x + half * sin, half * cos)  # centre of mass, half-way up the rod
        pole.velocity = (x_dot + half * cos * theta_dot, -half * sin * theta_dot)

        space = pymunk.Space()
        space.gravity = (0.0, -self.gravity)
        rail = self.track_half_length
        track = pymunk.GrooveJoint(space.static_body, cart, (-rail, 0.0), (rail, 0.0), (0.0, 0.0))
        hinge = pymunk.PivotJoint(cart, pole, (0.0, 0.0), (0.0, -half))  # local anchors
        space.add(cart, pole, track, hinge)
        self._space, self._cart, self._pole = space, cart, pole

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = min(max(float(action[0]), -1.0), 1.0)
        force = (self.force_mag * a, 0.0)
        sub_dt = self.dt / self.substeps
        for _ in range(self.substeps):
            self._cart.force = force  # pymunk clears forces after every step
            self._space.step(sub_dt)

        x, x_dot, theta, theta_dot = self.state
        if self.task == "balance":
            terminated = abs(theta) > self.theta_threshold or abs(x) > self.x_threshold
            reward = 0.0 if terminated else self.balance_reward(x, theta)
        else:
            terminated = False
            reward = self.swingup_reward(x, theta, a)
        return self.observe(x, x_dot, theta, theta_dot), reward, terminated, False, {}

    def balance_reward(self, x: float, theta: float) -> float:
        """1 upright in the centre, less the further off either is; 1/2 at either limit."""
        return 1.0 - (x / self.x_threshold) ** 2 / 2 - (theta / self.theta_threshold) ** 2 / 2

    def swingup_reward(self, x: float, theta: float, a: float) -> float:
        """Upright (0..1) times centred (1/2..1) minus an action cost; in [-0.01, 1]."""
        upright = (1.0 + math.cos(theta)) / 2
        centred = 1.0 - (x / self.x_threshold) ** 2 / 2
        return upright * centred - self.action_cost * a * a

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        x, x_dot, theta, theta_dot = self.np_random.uniform(-1.0, 1.0, size=4) * self.start_spread
        if self.task == "swingup":
            theta += math.pi
        self.state = (x, x_dot, theta, theta_dot)
        return self.observe(*self.state), {}

    @property
    def start_spread(self) -> np.ndarray:
        """Half-widths of the uniform start of (x, x_dot, theta, theta_dot)."""
        if self.task == "balance":
            return np.array([1.0, 0.5, 0.05, 0.05])
        return np.full(4, 0.05)

    @classmethod
    def observe(cls, x, x_dot, theta, theta_dot) -> np.ndarray:
        """The observation of a state (numbers, or arrays of states: one row each)."""
        sx, sv, sw = cls.obs_scales
        columns = (x / sx, x_dot / sv, np.cos(theta), np.sin(theta), theta_dot / sw)
        return np.stack(np.broadcast_arrays(*columns), axis=-1).astype(np.float32)

    # ---- drawing -------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        """A `(300, 400, 3)` uint8 frame: track with end stops, cart, pole, hinge."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() was called without a render_mode; "
                "make the environment with render_mode='rgb_array'."
            )
            return None
        from PIL import Image, ImageDraw  # lazily: training never draws

        image = Image.new("RGB", (self.screen_width, self.screen_height), (255, 255, 255))
        draw = ImageDraw.Draw(image)
        end, (x, _, theta, _) = self.x_threshold, self.state
        draw.line([self._px(-end, 0), self._px(end, 0)], fill=(120, 120, 120), width=2)
        for stop in (-end, end):
            draw.line([self._px(stop, -0.15), self._px(stop, 0.15)], fill=(200, 60, 60), width=3)
        draw.rectangle([self._px(x - 0.25, 0.15), self._px(x + 0.25, -0.15)], fill=(40, 40, 40))

        tip_x, tip_y = x + self.pole_length * math.sin(theta), self.pole_length * math.cos(theta)
        nx, ny = 0.04 * math.cos(theta), -0.04 * math.sin(theta)  # half the pole's width, across
        corners = [(x - nx, -ny), (x + nx, ny), (tip_x + nx, tip_y + ny), (tip_x - nx, tip_y - ny)]
        draw.polygon([self._px(*c) for c in corners], fill=(204, 153, 102))
        cx, cy = self._px(x, 0)
        draw.ellipse([cx - 4, cy - 4, cx + 4, cy + 4], fill=(130, 130, 200))
        return np.array(image)

    def _px(self, x: float, y: float) -> tuple[float, float]:
        """World metres to pixels: the track's centre at mid-screen, the track and a pole
        length either side across the width, y up."""
        scale = self.screen_width / (2 * (self.x_threshold + self.pole_length))
        return self.screen_width / 2 + x * scale, self.screen_height / 2 - y * scale
