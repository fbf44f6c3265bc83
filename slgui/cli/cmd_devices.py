"""``slgui devices ...``: list hardware, check rig profiles, plan camera-projector timing.

    slgui devices list [--producer X.cti ...]     GenTL cameras, serial ports, DLPC350 boards
    slgui devices profiles                        bundled rig profiles
    slgui devices check-profile NAME|FILE         schema + drivers + parameters (no hardware)
    slgui devices sync-plan --exposure 6250 --illumination 1400 --period 6250 [--json]
"""
from __future__ import annotations

import json


def register(sub) -> None:
    p = sub.add_parser("devices", help="list devices, check rig profiles, plan synchronisation")
    dsub = p.add_subparsers(dest="devices_cmd", metavar="ACTION")

    q = dsub.add_parser("list", help="GenTL cameras, serial ports and DLPC350 boards present")
    q.add_argument("--producer", action="append", default=None,
                   help="GenTL producer .cti (default: GENICAM_GENTL64_PATH)")
    q.set_defaults(func=_list)

    q = dsub.add_parser("profiles", help="bundled rig profiles")
    q.set_defaults(func=_profiles)

    q = dsub.add_parser("check-profile", help="validate a rig profile (no hardware touched)")
    q.add_argument("profile", help="bundled name or .toml file")
    q.set_defaults(func=_check)

    q = dsub.add_parser("sync-plan", help="frame rate, duty cycles and constraint checks")
    q.add_argument("--exposure", type=float, required=True, help="camera exposure (us)")
    q.add_argument("--illumination", type=float, help="projector illumination (us; default = exposure)")
    q.add_argument("--pulse", type=float, default=10.0, help="trigger pulse width (us)")
    q.add_argument("--period", type=float, help="trigger period (us; default: the fastest valid)")
    q.add_argument("--readout", type=float, default=0.0, help="camera readout time (us)")
    q.add_argument("--serial-readout", action="store_true",
                   help="the camera cannot read out while exposing (CCD like the GE680)")
    q.add_argument("--delay", type=float, default=0.0, help="projector trigger delay (us)")
    q.add_argument("--projector-gap", type=float, default=0.0,
                   help="projector dead time between patterns (DLPC350: 230 us)")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=_sync)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def _list(args) -> int:
    from serial.tools import list_ports

    from ..devices.dlpc350.transport import list_dlpc350
    from ..devices.gentl_camera import list_gentl_devices

    try:
        cams = list_gentl_devices(args.producer)
        print(f"GenTL cameras ({len(cams)}):")
        for c in cams:
            print(f"  {c['id_']:<24} serial {c['serial_number']!s:<18} {c['vendor']} {c['model']}")
    except ValueError as e:
        print(f"GenTL cameras: none ({e})")
    ports = list(list_ports.comports())
    print(f"serial ports ({len(ports)}):")
    for p in ports:
        print(f"  {p.device:<24} {p.description}")
    try:
        boards = list_dlpc350()
    except Exception as e:   # hidapi backend missing on this system
        boards = []
        print(f"DLPC350 boards: unavailable ({e})")
    else:
        print(f"DLPC350 boards ({len(boards)}):")
        for b in boards:
            print(f"  {b['path']:<24} serial {b['serial']}")
    return 0


def _profiles(args) -> int:
    from ..io.profiles import load_profile
    from ..io.resources import list_profiles

    for name in list_profiles():
        p = load_profile(name)
        print(f"{name:<20} {p.description}")
    return 0


def _check(args) -> int:
    from ..devices.registry import check_profile
    from ..io.profiles import load_profile

    p = load_profile(args.profile)
    check_profile(p)
    roles = ", ".join(f"{r}={p.driver(r)}" for r in ("camera", "projector", "trigger", "stage", "focus"))
    print(f"{p.name}: ok ({roles})")
    if p.sync:
        from ..devices.sync import plan_sync

        s = p.sync
        if {"exposure_us", "pulse_width_us", "period_us"} <= set(s):
            plan = plan_sync(s["exposure_us"], s.get("illumination_us", s["exposure_us"]),
                             s["pulse_width_us"], s["period_us"],
                             trigger_delay_us=s.get("trigger_delay_us", 0.0),
                             readout_us=s.get("readout_us", 0.0),
                             overlapped_readout=s.get("overlapped_readout", True),
                             projector_gap_us=s.get("projector_gap_us", 0.0))
            plan.check()
            print(f"sync: {plan.frame_rate_hz:.2f} Hz, camera duty {100 * plan.camera_duty:.1f} %, "
                  f"projector duty {100 * plan.projector_duty:.1f} %")
    return 0


def _sync(args) -> int:
    from ..devices.sync import fastest_plan, plan_sync

    kw = dict(trigger_delay_us=args.delay, readout_us=args.readout,
              overlapped_readout=not args.serial_readout, projector_gap_us=args.projector_gap)
    illum = args.illumination if args.illumination is not None else args.exposure
    if args.period is None:
        plan = fastest_plan(args.exposure, illum, args.pulse, **kw)
    else:
        plan = plan_sync(args.exposure, illum, args.pulse, args.period, **kw)
    print(json.dumps(plan.to_dict(), indent=1) if args.json else plan.summary())
    if not plan.ok:
        raise ValueError("; ".join(plan.violations))
    return 0
