"""Test scaffolding: a small, honest stand-in for wetclutch-ecu on python-can's virtual bus.

Physics: an inertia_stop rig (input inertia J spun up by the rig motor, output held at 0), an
apply pressure with a first-order lag (20 ms, 0 = none), model steps of dt/substeps (1 ms),
F = max(0, p A - F_spring), clutch torque
T = n mu F Rm opposing the slip, Euler steps of dt, a lumped bulk temperature
m cp dT/dt = P - hA (T - T_oil) and a hot spot T_hot = T_bulk + r_hot P. The command side follows
the ECU contract: E2E Profile 1 checks (autosar-e2e used directly), safe state after 5 cycles
without a valid PressureCmd, 3 consecutive valid ones to leave it. Status (E2E) and Speeds every
cycle, Thermal and EnergyWear every 10 cycles, DiagRx/DiagRt/DiagBus every 100 cycles.

It deliberately shares no code with the package under test apart from the DBC file.
"""
from __future__ import annotations

import collections
import math
import socket
import threading
import time
from pathlib import Path

import can
import cantools
import e2e.p01 as p01

DBC_PATH = Path(__file__).resolve().parents[2] / "dbc" / "wetclutch.dbc"
RPM = 2.0 * math.pi / 60.0


class FakeEcu:
    def __init__(self, channel: str, *, j_in_kgm2: float = 0.05, faces: int = 4,
                 mu: float = 0.1, mu_static: float | None = None, v_stribeck_rpm: float = 200.0,
                 piston_area_m2: float = 0.01, spring_force_N: float = 0.0,
                 r_mean_m: float = 0.075, pressure_lag_s: float = 0.02,
                 spinup_rpm_s: float = 20000.0, dt_s: float = 0.01, substeps: int = 10,
                 m_cp_J_K: float = 500.0,
                 hA_W_K: float = 2.0, r_hot_K_W: float = 0.002, oil_temp_C: float = 40.0,
                 timeout_cycles: int = 50, burst: bool = True) -> None:
        self.burst = burst
        # timeout_cycles: the contract says 5; the default is looser because this Python thread
        # and the bench's share a loaded CPU (tens of ms of scheduling stalls were measured).
        self.timeout_cycles = timeout_cycles
        self.db = cantools.database.load_file(str(DBC_PATH))
        self.channel = channel
        self.j, self.n, self.mu_k = j_in_kgm2, faces, mu
        self.mu_s = mu if mu_static is None else mu_static
        self.v_s_rpm = v_stribeck_rpm
        self.area, self.f_spring, self.rm = piston_area_m2, spring_force_N, r_mean_m
        self.lag, self.spinup, self.dt = pressure_lag_s, spinup_rpm_s, dt_s
        self.substeps = substeps  # model steps per frame cycle (the real ECU: 1 ms in 10 ms)
        self.m_cp, self.hA, self.r_hot, self.oil = m_cp_J_K, hA_W_K, r_hot_K_W, oil_temp_C
        ids = {m.name: m for m in self.db.messages}
        self.msg = ids
        self.did = {name: int(m.dbc.attributes["E2E_DataID"].value)
                    for name, m in ids.items() if "E2E_DataID" in m.dbc.attributes}
        # state
        self.w_in = 0.0  # rad/s
        self.p_cmd = 0.0
        self.p_cmd_max = 0.0
        self.apply_t: float | None = None  # wall-clock start of the first cycle with pressure
        self.p_act = 0.0
        self.rig_mode, self.rig_target_rpm = 2, 0.0
        self.safe, self.missed, self.consecutive = True, timeout_cycles, 0
        self.last_counter: dict[str, int] = {}
        self.crc_errors = self.seq_errors = 0
        self.locked = False
        self.temp = oil_temp_C
        self.energy_J = self.energy_total_J = 0.0
        self.heat_W = 0.0
        self.torque = 0.0
        self.mu_now = mu
        self.status_counter = 0
        self.cycle = 0
        self.valid_pressure_frames = 0
        # fault injection on the next Status frames: corrupt the CRC, repeat the previous
        # counter, drop the frame (counter consumed, as a frame lost on the bus)
        self.corrupt_status = 0
        self.repeat_status = 0
        self.skip_status = 0
        # the next EnergyWear frames sent while locked are lost on the way (a receiver that
        # falls behind)
        self.lose_energy_wear_locked = 0
        self.stall_s = 0.0
        self._stop = threading.Event()
        self._pending: collections.deque = collections.deque()
        self._stamp = 0.0
        self._thread: threading.Thread | None = None
        self.bus = None

    # ------------------------------------------------------------------ commands
    def _e2e_ok(self, name: str, data: bytes) -> bool:
        if len(data) != 8 or not p01.e2e_p01_check(bytearray(data), self.did[name]):
            self.crc_errors += 1
            return False
        counter = data[1] & 0x0F
        last = self.last_counter.get(name)
        if counter > 14 or counter == last:
            self.seq_errors += 1
            return False
        self.last_counter[name] = counter
        return True

    def _receive(self, until: float) -> bool:
        """Applies the frames that arrived before ``until`` (their bus timestamps), so a
        delayed thread still applies each command in the cycle it was due."""
        while True:
            msg = self.bus.recv(timeout=0)
            if msg is None:
                break
            self._pending.append(msg)
        got_pressure = False
        while self._pending and self._pending[0].timestamp <= until:
            msg = self._pending.popleft()
            for name in ("PressureCmd", "RigCmd", "RigLoadCmd"):
                if msg.arbitration_id == self.msg[name].frame_id:
                    if not self._e2e_ok(name, bytes(msg.data)):
                        break
                    sig = self.msg[name].decode(bytes(msg.data), decode_choices=False)
                    if name == "PressureCmd":
                        self.p_cmd = sig["Pressure_kPa"]
                        self.p_cmd_max = max(self.p_cmd_max, self.p_cmd)
                        got_pressure = True
                        self.valid_pressure_frames += 1
                    elif name == "RigCmd":
                        if sig["RigMode"] != 0:
                            self.rig_mode = sig["RigMode"]
                            self.rig_target_rpm = sig["RigSpeedIn_rpm"]
                        if sig["RigMode"] == 2:
                            self.energy_J = 0.0
                            self.apply_t = None
                    elif name == "RigLoadCmd":
                        self.oil = sig["OilTempCmd_C"]
                    break
        return got_pressure

    # ------------------------------------------------------------------ physics
    def mu_of(self, slip_rpm: float) -> float:
        v = abs(slip_rpm)
        return self.mu_k + (self.mu_s - self.mu_k) * math.exp(-v / self.v_s_rpm)

    def _step(self, valid: bool) -> None:
        """One frame cycle: the command supervision, then ``substeps`` model steps."""
        if valid:
            self.missed, self.consecutive = 0, self.consecutive + 1
            if self.safe and self.consecutive >= 3:
                self.safe = False
        else:
            self.missed, self.consecutive = self.missed + 1, 0
            if self.missed >= self.timeout_cycles:
                self.safe = True
        p_target = 0.0 if self.safe else self.p_cmd
        if p_target > 0 and self.apply_t is None:
            self.apply_t = self.t_start + self.cycle * self.dt
        for _ in range(self.substeps):
            self._model_step(p_target, self.dt / self.substeps)

    def _model_step(self, p_target: float, dt: float) -> None:
        if self.lag > 0:
            self.p_act += (p_target - self.p_act) * min(1.0, dt / self.lag)
        else:
            self.p_act = p_target
        force = max(0.0, self.p_act * 1000.0 * self.area - self.f_spring)
        self.mu_now = self.mu_of(self.w_in / RPM)
        capacity = self.n * self.mu_now * force * self.rm
        if self.rig_mode == 1:  # SPIN_UP: the motor imposes the speed ramp
            self.locked = False
            target = self.rig_target_rpm * RPM
            step = self.spinup * RPM * dt
            self.w_in = target if abs(target - self.w_in) <= step else \
                self.w_in + math.copysign(step, target - self.w_in)
            self.torque = math.copysign(capacity, self.w_in) if self.w_in else 0.0
            self.heat_W = self.torque * self.w_in
        elif self.locked and force > 0:  # COAST, locked to the held output: nothing moves
            self.torque = 0.0
            self.heat_W = 0.0
        else:  # COAST: free input inertia against the held output
            self.locked = False
            self.torque = math.copysign(capacity, self.w_in) if self.w_in else 0.0
            dw = -self.torque / self.j * dt
            if self.w_in != 0 and abs(dw) >= abs(self.w_in):
                # stops within this step: exactly the remaining kinetic energy is dissipated
                e = 0.5 * self.j * self.w_in ** 2
                self.heat_W = e / dt
                self.w_in = 0.0
                self.locked = force > 0
            else:
                w_mid = self.w_in + 0.5 * dw
                e = self.torque * w_mid * dt
                self.heat_W = self.torque * w_mid
                self.w_in += dw
            self.energy_J += e
            self.energy_total_J += e
        self._thermal(dt)

    def _thermal(self, dt: float) -> None:
        self.temp += (self.heat_W - self.hA * (self.temp - self.oil)) / self.m_cp * dt

    # ------------------------------------------------------------------ frames
    def _send(self, name: str, signals: dict, e2e: bool = False) -> None:
        m = self.msg[name]
        full = {s.name: 0 for s in m.signals}
        full.update(signals)
        data = bytearray(m.encode(full, strict=False))
        if e2e:
            counter = self.status_counter
            if self.repeat_status > 0:
                self.repeat_status -= 1
                counter = (counter - 1) % 15
            else:
                self.status_counter = (counter + 1) % 15
                if self.skip_status > 0:  # lost on the way: counter used, frame never arrives
                    self.skip_status -= 1
                    return
            data[1] = (data[1] & 0xF0) | counter
            p01.e2e_p01_protect(data, self.did[name], increment_counter=False)
            if self.corrupt_status > 0:
                self.corrupt_status -= 1
                data[0] ^= 0x5A
        # stamped with the wall-clock end of its cycle (wetclutch-ecu stamps by wall time)
        self.bus.send(can.Message(timestamp=self._stamp, arbitration_id=m.frame_id,
                                  data=bytes(data), is_extended_id=False))

    def _publish(self, first_cycle: int) -> None:
        """The frames of the cycles since ``first_cycle`` (one Status/Speeds, as wetclutch-ecu
        sends after catching up), stamped with the end of the last cycle on the wall clock."""
        self._stamp = self.t_start + self.cycle * self.dt

        def crossed(period: int) -> bool:
            return (self.cycle - 1) // period != (first_cycle - 1) // period

        slip_rpm = self.w_in / RPM
        state = 2 if self.locked else (1 if abs(self.torque) > 0 and slip_rpm != 0 else 0)
        self._send("Status", {
            "ClutchState": state, "Regime": 0, "Torque_Nm": max(-1638.4, min(1638.35, self.torque)),
            "Slip_rpm": slip_rpm, "Mu": min(0.51, self.mu_now),
            "FaultCmdTimeout": int(self.safe), "SafeState": int(self.safe),
            "FaultE2E": 0, "FaultTempWarn": 0, "FaultTempCrit": 0, "FaultModel": 0,
            "FaultBus": 0, "FaultOverrun": 0}, e2e=True)
        self._send("Speeds", {"SpeedIn_rpm": slip_rpm, "SpeedOut_rpm": 0.0,
                              "PressureAct_kPa": self.p_act,
                              "Force_N": max(0.0, self.p_act * 1000.0 * self.area - self.f_spring)})
        if crossed(10):
            self._send("Thermal", {"TempBulk_C": self.temp,
                                   "TempHot_C": self.temp + self.r_hot * self.heat_W,
                                   "OilTemp_C": self.oil, "HeatPower_W": max(0.0, self.heat_W)})
            if self.locked and self.lose_energy_wear_locked > 0:
                self.lose_energy_wear_locked -= 1
            else:
                self._send("EnergyWear", {"EnergyEngage_kJ": self.energy_J / 1000.0,
                                          "EnergyTotal_kJ": self.energy_total_J / 1000.0,
                                          "WearDepth_um": 0.0, "LiningRemaining_pct": 100.0})
        if crossed(100):
            self._send("DiagRx", {"CrcErrors": self.crc_errors, "SeqErrors": self.seq_errors})
            self._send("DiagRt", {"Uptime_s": int(self.cycle * self.dt)})
            self._send("DiagBus", {})

    def _run(self) -> None:
        """A real-time loop on the wall clock: cycle k covers t_start + [k, k+1) dt. After a
        stall of this thread (a loaded CPU) the missed cycles are computed at once, each with
        its frames and their due timestamps (``burst``; wetclutch-ecu instead sends one set
        after catching up: burst=False)."""
        while not self._stop.is_set():
            if self.stall_s > 0:  # injected: this thread stops as a descheduled ECU would
                time.sleep(self.stall_s)
                self.stall_s = 0.0
            due = int((time.time() - self.t_start) / self.dt)
            first = self.cycle
            while self.cycle < due:
                valid = self._receive(until=self.t_start + self.cycle * self.dt)
                self._step(valid)
                self.cycle += 1
                if self.burst:
                    self._publish(self.cycle - 1)
            if self.cycle > first and not self.burst:
                self._publish(first)
            delay = self.t_start + (self.cycle + 1) * self.dt - time.time()
            if delay > 0:
                self._stop.wait(delay)

    def start(self) -> "FakeEcu":
        self.t_start = time.time()
        self.bus = can.Bus(interface="virtual", channel=self.channel, preserve_timestamps=True)
        self._thread = threading.Thread(target=self._run, name="fake-ecu", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        if self.bus is not None:
            self.bus.shutdown()

    def __enter__(self) -> "FakeEcu":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


class SocketcandBridge:
    """A minimal socketcand raw-mode server (linux-can/socketcand doc/protocol.md) that bridges
    TCP clients to a virtual-bus channel, so a CLI subprocess can reach a FakeEcu."""

    def __init__(self, channel: str, can_channel_name: str = "vcan0",
                 spoil_handshakes: int = 0, inject_after: int = 0,
                 inject: bytes = b"") -> None:
        self.channel = channel
        # after this many frames to a client, send it ``inject`` once (a malformed element)
        self.inject_after, self.inject = inject_after, inject
        # the first N clients get the rawmode "< ok >" glued to a frame in one segment, as a
        # careless server would send it (python-can's client then fails its handshake)
        self.spoil_handshakes = spoil_handshakes
        self.connections = 0
        self.name = can_channel_name
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(4)
        self.port = self.sock.getsockname()[1]
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self.clients = 0

    def __enter__(self) -> "SocketcandBridge":
        t = threading.Thread(target=self._accept, daemon=True)
        t.start()
        self._threads.append(t)
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self.sock.close()
        for t in self._threads:
            t.join(2.0)

    def _accept(self) -> None:
        self.sock.settimeout(0.1)
        while not self._stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except OSError:
                continue
            t = threading.Thread(target=self._serve, args=(conn,), daemon=True)
            t.start()
            self._threads.append(t)

    def _serve(self, conn: socket.socket) -> None:
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        bus = None
        try:
            conn.sendall(b"< hi >")
            conn.settimeout(5.0)
            if not conn.recv(256).startswith(f"< open {self.name} >".encode()):
                conn.sendall(b"< error unknown bus >")
                return
            conn.sendall(b"< ok >")
            if not conn.recv(256).startswith(b"< rawmode >"):
                return
            self.connections += 1
            if self.spoil_handshakes > 0:
                self.spoil_handshakes -= 1
                conn.sendall(b"< ok >< frame 201 0.000000 0000000000000000 >")
                return
            conn.sendall(b"< ok >")
            # python-can's client reads the reply with one recv() and wants exactly "< ok >":
            # give it time to do so before the first frame can share its TCP segment
            time.sleep(0.3)
            bus = can.Bus(interface="virtual", channel=self.channel)
            self.clients += 1
            conn.settimeout(0.0)
            buf = b""
            sent = 0
            while not self._stop.is_set():
                msg = bus.recv(timeout=0.005)
                while msg is not None:
                    line = (f"< frame {msg.arbitration_id:03X} {msg.timestamp:.6f} "
                            f"{bytes(msg.data).hex().upper()} >")
                    conn.sendall(line.encode())
                    sent += 1
                    if self.inject and sent == self.inject_after:
                        conn.sendall(self.inject)
                    msg = bus.recv(timeout=0)
                try:
                    chunk = conn.recv(4096)
                    if chunk == b"":
                        return
                    buf += chunk
                except BlockingIOError:
                    pass
                while b">" in buf:
                    elem, buf = buf.split(b">", 1)
                    parts = elem.decode().strip().lstrip("<").split()
                    if len(parts) >= 3 and parts[0] == "send":
                        can_id, n = int(parts[1], 16), int(parts[2])
                        data = bytes(int(b, 16) for b in parts[3:3 + n])
                        bus.send(can.Message(arbitration_id=can_id, data=data,
                                             is_extended_id=len(parts[1]) == 8))
        except OSError:
            return
        finally:
            if bus is not None:
                bus.shutdown()
            conn.close()
