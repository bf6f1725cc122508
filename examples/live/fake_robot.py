#!/usr/bin/env python3
"""A fake robot that speaks horde's live protocol (docs/live-robot.md).

A one-dimensional robot on a 1 m track drives toward a wall. It has a front
IR proximity sensor ("ir0", 0..255, rising steeply near the wall), a bump
sensor, its position, its velocity, and its wheel's velocity as the
Critterbot's front-left wheel reads it ("wheel0_velocity", rad/s, negative
driving forward), and the three actions of the Horde paper's first
experiment: forward, reverse, rest. The sensor names are those of
examples/hordes/time_to_obstacle.toml, whose behaviour runs on it as it is.

It is the TCP server; horde connects to it:

    python3 examples/live/fake_robot.py --port 5555 &
    horde run HORDEFILE --live tcp://127.0.0.1:5555

With --spawn it runs horde itself as a child and talks over horde's
stdin/stdout instead (horde's --live stdio):

    python3 examples/live/fake_robot.py --spawn "horde run HORDEFILE --live stdio"

--behaviour says who chooses the actions: "horde" (the default: the robot does
what each answer says), "cycle" (the robot drives forward until the IR reading
passes NEAR_WALL, 250, where the time-to-obstacle demon's question ends, or
it bumps, reverses for 1 s, rests for 0.5 s, and again: the paper's kind of
behaviour, sent with b = 1) or "random" (uniform, b = 1/3).

Only the Python standard library is used.
"""

import argparse
import json
import math
import os
import random
import select
import shlex
import socket
import subprocess
import sys
import time

SENSORS = ["ir0", "bump", "position", "velocity", "wheel0_velocity"]
ACTIONS = ["forward", "reverse", "rest"]
FORWARD, REVERSE, REST = range(3)

TRACK = 1.0        # m, from the back wall (x = 0) to the front wall (x = TRACK)
SPEED = 0.3        # m/s commanded by forward / reverse
TAU = 0.1          # s, the wheels' first-order response
IR_RANGE = 0.2     # m, the IR reading's decay length
IR_NOISE = 1.5     # sd of the IR reading's noise
WHEEL_RADIUS = 0.035  # m, the Critterbot's: 0.3 m/s is 8.6 rad/s
# The "cycle" behaviour reverses once ir0 passes this: the reading at which
# examples/hordes/time_to_obstacle.toml's demon ends (gamma = "ir0 <= 250"),
# so that each forward run ends where the question does.
NEAR_WALL = 250


class Robot:
    """The physics: a point on a track with a first-order wheel response."""

    def __init__(self, time_step, seed, start):
        self.dt = time_step
        self.rng = random.Random(seed)
        self.x = start
        self.v = 0.0
        self.bump = 0.0
        self.bumps = 0

    def step(self, action):
        target = {FORWARD: SPEED, REVERSE: -SPEED, REST: 0.0}[action]
        self.v += (target - self.v) * (1.0 - math.exp(-self.dt / TAU))
        self.x += self.v * self.dt
        self.bump = 0.0
        if self.x >= TRACK:
            self.x, self.v, self.bump = TRACK, 0.0, 1.0
            self.bumps += 1
        elif self.x <= 0.0:
            self.x, self.v = 0.0, 0.0

    def sensors(self):
        ir = 255.0 * math.exp(-(TRACK - self.x) / IR_RANGE) + self.rng.gauss(0.0, IR_NOISE)
        return [round(min(max(ir, 0.0), 255.0), 3), self.bump, round(self.x, 6),
                round(self.v, 6), round(-self.v / WHEEL_RADIUS, 6)]


class Cycle:
    """Forward until near the wall, reverse for 1 s, rest for 0.5 s, again."""

    def __init__(self, time_step):
        self.reverse_steps = max(1, round(1.0 / time_step))
        self.rest_steps = max(1, round(0.5 / time_step))
        self.phase, self.left = FORWARD, 0

    def choose(self, sensors):
        if self.phase == FORWARD and (sensors[0] > NEAR_WALL or sensors[1] > 0):
            self.phase, self.left = REVERSE, self.reverse_steps
        elif self.phase != FORWARD:
            self.left -= 1
            if self.left <= 0:
                if self.phase == REVERSE:
                    self.phase, self.left = REST, self.rest_steps
                else:
                    self.phase = FORWARD
        return self.phase, 1.0


class Channel:
    """Lines over a pair of file descriptors (a socket, or a child's pipes)."""

    def __init__(self, in_fd, out_fd):
        self.in_fd, self.out_fd = in_fd, out_fd
        self.buf = b""
        self.closed = False

    def send(self, message):
        data = (json.dumps(message, separators=(",", ":")) + "\n").encode()
        try:
            while data:
                data = data[os.write(self.out_fd, data):]
        except OSError:  # horde is gone: EPIPE, ECONNRESET
            self.closed = True

    def read(self, timeout):
        """The next parsed line, or None on timeout or when horde is gone."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            nl = self.buf.find(b"\n")
            if nl >= 0:
                line, self.buf = self.buf[:nl], self.buf[nl + 1:]
                try:
                    return json.loads(line)
                except ValueError:
                    print(f"fake_robot: not JSON from horde: {line[:60]!r}", file=sys.stderr)
                    continue
            wait = None if deadline is None else max(0.0, deadline - time.monotonic())
            ready, _, _ = select.select([self.in_fd], [], [], wait)
            if not ready:
                return None
            try:
                chunk = os.read(self.in_fd, 65536)
            except OSError:
                chunk = b""
            if not chunk:
                self.closed = True
                return None
            self.buf += chunk


def session(channel, args):
    """One session: hello, observations answered by actions, bye."""
    robot = Robot(args.time_step, args.seed, args.start)
    own = {"cycle": Cycle(args.time_step), "random": None, "horde": None}[args.behaviour]
    rng = random.Random(args.seed + 1)
    channel.send({"type": "hello", "robot": "wall-track", "sensors": SENSORS,
                  "actions": ACTIONS, "time_step": args.time_step})
    action, late, steps = REST, 0, 0
    next_tick = time.monotonic()
    while args.steps == 0 or steps < args.steps:
        t = round(steps * args.time_step, 9)
        sensors = robot.sensors()
        obs = {"type": "observation", "t": t, "sensors": sensors}
        if args.behaviour == "cycle":
            obs["action"], obs["b"] = own.choose(sensors)
        elif args.behaviour == "random":
            obs["action"], obs["b"] = rng.randrange(len(ACTIONS)), 1.0 / len(ACTIONS)
        channel.send(obs)
        if channel.closed:
            break
        # Lockstep: wait for this observation's answer. In real time, wait at
        # most until the next tick and keep the previous action when late;
        # answers to older observations (matched by "t") are dropped.
        next_tick += args.time_step
        answered = False
        while not answered:
            timeout = max(0.0, next_tick - time.monotonic()) if args.realtime else None
            m = channel.read(timeout)
            if m is None:
                break
            if m.get("type") == "bye":
                channel.closed = True
                break
            if m.get("type") == "action" and m.get("t") == t:
                action, answered = int(m["action"]), True
        if channel.closed:
            break
        if not answered:
            late += 1
        if "action" in obs:
            action = obs["action"]
        robot.step(action)
        steps += 1
        if args.realtime:
            time.sleep(max(0.0, next_tick - time.monotonic()))
    if not channel.closed:
        channel.send({"type": "bye"})
    print(f"fake_robot: {steps} steps, {robot.bumps} bumps, {late} late answers",
          file=sys.stderr)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--host", default="127.0.0.1", help="address to listen on")
    p.add_argument("--port", type=int, default=5555, help="TCP port to listen on")
    p.add_argument("--steps", type=int, default=1000,
                   help="observations per session, then bye (0: until horde stops)")
    p.add_argument("--time-step", type=float, default=0.03, help="seconds per step")
    p.add_argument("--behaviour", choices=["horde", "cycle", "random"], default="horde",
                   help="who chooses the actions")
    p.add_argument("--realtime", action="store_true",
                   help="pace the steps by the clock instead of waiting for each answer")
    p.add_argument("--seed", type=int, default=1, help="seed of the sensor noise")
    p.add_argument("--start", type=float, default=0.2, help="start position in m (0..1)")
    p.add_argument("--sessions", type=int, default=1,
                   help="sessions to serve one after another (0: forever)")
    p.add_argument("--spawn", metavar="CMD",
                   help="run CMD (e.g. 'horde run H.toml --live stdio') and talk over its stdio")
    args = p.parse_args()
    if args.time_step <= 0:
        p.error("--time-step must be > 0")

    if args.spawn:
        child = subprocess.Popen(shlex.split(args.spawn), stdin=subprocess.PIPE,
                                 stdout=subprocess.PIPE)
        channel = Channel(child.stdout.fileno(), child.stdin.fileno())
        session(channel, args)
        child.stdin.close()
        # Read what horde still writes until it exits, so that it never blocks
        # on a full pipe; anything that is not a protocol line is shown.
        for line in child.stdout:
            if not line.startswith(b'{"type":'):
                sys.stderr.buffer.write(line)
        sys.exit(child.wait())

    with socket.create_server((args.host, args.port)) as server:
        print(f"fake_robot: listening on tcp://{args.host}:{args.port}", file=sys.stderr)
        served = 0
        while args.sessions == 0 or served < args.sessions:
            conn, peer = server.accept()
            with conn:
                conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                print(f"fake_robot: horde connected from {peer[0]}:{peer[1]}", file=sys.stderr)
                session(Channel(conn.fileno(), conn.fileno()), args)
                conn.shutdown(socket.SHUT_WR)
                rest = Channel(conn.fileno(), conn.fileno())
                while not rest.closed and rest.read(1.0) is not None:
                    pass  # wait (a little) for horde to close its side
            served += 1


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt:
        pass
