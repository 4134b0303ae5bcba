#!/usr/bin/env python3
"""Runs gouge-server the way deploy/gouge-server.service would, without systemd.

systemd is not PID 1 in a build container, so `systemd-run` cannot apply the
unit. This script rebuilds the parts of the sandbox that decide whether the
server can run at all, from the unit file itself (so an edit to the unit is
what gets tested):

  seccomp   SystemCallFilter= lines (groups expanded by `systemd-analyze
            syscall-filter`, processed in order as systemd does), with
            SystemCallErrorNumber= as the answer to a denied call, plus the
            filters systemd derives from RestrictRealtime=,
            MemoryDenyWriteExecute= and RestrictAddressFamilies=
  mounts    a private mount namespace: every mount read-only
            (ProtectSystem=strict), empty /tmp and /var/tmp (PrivateTmp=),
            empty /home, /root, /run/user (ProtectHome=), a minimal /dev
            (PrivateDevices=), the state directory at /var/lib/gouge
            (StateDirectory=) as the only writable place
  others    new IPC, UTS and PID namespaces, an unprivileged user (DynamicUser=),
            no capabilities (CapabilityBoundingSet=), no_new_privs
            (NoNewPrivileges=), UMask=

Not reproduced (they cannot stop a start): cgroup limits (MemoryMax=,
TasksMax=), ProtectProc=/ProcSubset= (/proc is the container's),
PrivateUsers=, RestrictNamespaces=, LockPersonality=, the ProtectKernel*
settings.

  unit_sandbox.py run UNIT STATE_DIR VAR=VALUE... [--strace FILE]
      ExecStartPre= then ExecStart= in the sandbox; VAR=VALUE override the
      unit's Environment=; /usr/local/bin/gouge-server is taken from
      $GOUGE_SERVER_BINARY. Exit status: ExecStart's.
  unit_sandbox.py denied UNIT SYSCALL...
      prints those of the named calls the unit's filter denies.
  unit_sandbox.py exec UNIT -- COMMAND...   (internal: load the filter, exec)

Needs root (namespaces, mounts), util-linux (unshare, setpriv) and
python3-seccomp; `check` exits 77 (skipped) without them.
"""
import os
import re
import shlex
import shutil
import subprocess
import sys

INSTALLED_BINARY = "/usr/local/bin/gouge-server"
STATE_MOUNT = "/var/lib/gouge"
SANDBOX_UID = 61234  # DynamicUser= picks one from 61184-65519
SKIP = 77
CALLS_VARIABLE = "GOUGE_SANDBOX_ALLOWED_CALLS"


def parse_unit(path):
    """[Service] settings: name -> list of values, in order (continuations joined)."""
    settings, section, pending = {}, None, ""
    with open(path) as f:
        for raw in f:
            line = pending + raw.rstrip("\n")
            if line.endswith("\\"):
                pending = line[:-1] + " "
                continue
            pending = ""
            stripped = line.strip()
            if not stripped or stripped[0] in "#;":
                continue
            if stripped.startswith("["):
                section = stripped.strip("[]")
                continue
            if section == "Service" and "=" in stripped:
                key, value = stripped.split("=", 1)
                settings.setdefault(key.strip(), []).append(value.strip())
    return settings


def yes(settings, key):
    return settings.get(key, ["no"])[-1].lower() in ("yes", "true", "1", "on")


_groups = {}


def expand(item):
    """Names of the calls in `item` (a call name or an @group)."""
    if not item.startswith("@"):
        return {item}
    if item not in _groups:
        out = subprocess.run(["systemd-analyze", "syscall-filter", item], check=True,
                             capture_output=True, text=True).stdout
        names = set()
        for line in out.splitlines()[1:]:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            names |= expand(line)
        _groups[item] = names
    return _groups[item]


def allowed_calls(settings):
    """The allow list systemd builds from the SystemCallFilter= lines.

    The first line decides the mode (allow list, or deny list with ~); each
    later line adds to (no ~) or removes from (~) the allow list."""
    lines = settings.get("SystemCallFilter", [])
    if not lines or lines[0].startswith("~"):
        raise SystemExit("unit_sandbox: the unit's first SystemCallFilter= is not an allow list")
    allowed = set()
    for line in lines:
        deny = line.startswith("~")
        names = set()
        for item in line.lstrip("~").split():
            names |= expand(item)
        allowed = allowed - names if deny else allowed | names
    return allowed


def errno_of(settings):
    import errno
    name = settings.get("SystemCallErrorNumber", [None])[-1]
    return getattr(errno, name) if name else None


def build_filter(settings, allowed):
    import errno
    import seccomp
    number = errno_of(settings)
    default = seccomp.ERRNO(number) if number is not None else seccomp.KILL_PROCESS
    f = seccomp.SyscallFilter(default)
    conditional = {}
    # RestrictRealtime=: sched_setscheduler may not ask for FIFO, RR or DEADLINE.
    if yes(settings, "RestrictRealtime"):
        conditional["sched_setscheduler"] = [
            [seccomp.Arg(1, seccomp.MASKED_EQ, 0xFF, policy)] for policy in (0, 3, 5)]  # OTHER, BATCH, IDLE
    # MemoryDenyWriteExecute=: no mapping both writable and executable, no
    # mprotect to executable.
    if yes(settings, "MemoryDenyWriteExecute"):
        prot_write, prot_exec = 0x2, 0x4
        conditional["mmap"] = [[seccomp.Arg(2, seccomp.MASKED_EQ, prot_write | prot_exec, v)]
                               for v in (0, prot_write, prot_exec)]
        for call in ("mprotect", "pkey_mprotect"):
            conditional[call] = [[seccomp.Arg(2, seccomp.MASKED_EQ, prot_exec, 0)]]
    # RestrictAddressFamilies=: socket() only for the listed families.
    # The others get EAFNOSUPPORT, as from systemd (libzmq tells it apart).
    families = settings.get("RestrictAddressFamilies")
    refused_families = []
    if families:
        import socket as sock
        listed = {int(getattr(sock, name)) for name in " ".join(families).split()}
        conditional["socket"] = [[seccomp.Arg(0, seccomp.EQ, f)] for f in sorted(listed)]
        refused_families = [f for f in range(64) if f not in listed]
    for call in sorted(allowed):
        try:
            if call in conditional:
                for args in conditional[call]:
                    f.add_rule(seccomp.ALLOW, call, *args)
            else:
                f.add_rule(seccomp.ALLOW, call)
        except (RuntimeError, ValueError):
            # A name with no number on this architecture (systemd skips those too).
            continue
    for family in refused_families:
        f.add_rule(seccomp.ERRNO(errno.EAFNOSUPPORT), "socket", seccomp.Arg(0, seccomp.EQ, family))
    return f


def cmd_exec(unit, command):
    settings = parse_unit(unit)
    os.umask(int(settings.get("UMask", ["0022"])[-1], 8))
    # The allow list comes from the caller (expanding it runs systemd-analyze,
    # which would otherwise show up in the probe's strace).
    allowed = os.environ.pop(CALLS_VARIABLE, "").split() or allowed_calls(settings)
    build_filter(settings, set(allowed)).load()
    os.execvp(command[0], command)


def cmd_denied(unit, calls):
    allowed = allowed_calls(parse_unit(unit))
    for call in calls:
        if call not in allowed:
            print(call)


def substitute(text, env):
    return re.sub(r"\$\{(\w+)\}|\$(\w+)", lambda m: env.get(m.group(1) or m.group(2), ""), text)


def exec_lines(settings, key, env, binary):
    """(may_fail, argv) of each Exec*= line, ${VAR} substituted."""
    out = []
    for line in settings.get(key, []):
        may_fail = line.startswith("-")
        line = line.lstrip("-@:+!")
        argv = [substitute(a, env) for a in shlex.split(line)]
        out.append((may_fail, argv))
    return out


MOUNT_SCRIPT = r"""
set -e
mount --make-rprivate /
# The real /dev stays reachable (in a private tmpfs) until its few allowed
# nodes are bound into the new one.
mount -t tmpfs tmpfs /mnt
mkdir /mnt/dev
mount --rbind /dev /mnt/dev
# The server where the unit names it, and this script and the unit beside it,
# copied in while the source tree is still visible (ProtectHome= hides a tree
# under /home or /root).
mount -t tmpfs -o mode=0755 tmpfs /usr/local/bin
cp "$BINARY" {bin}/gouge-server
cp "$WRAPPER" {bin}/.unit-sandbox.py
cp "$UNIT" {bin}/.gouge-server.service
chmod 0755 {bin}/gouge-server
chmod 0644 {bin}/.unit-sandbox.py {bin}/.gouge-server.service
# ProtectSystem=strict: every mount read-only ...
for m in $(awk '{print $2}' /proc/self/mounts | sort -u); do
    case $m in /proc*|/sys*|/dev*|/mnt*) continue ;; esac
    mount -o remount,bind,ro "$m" 2>/dev/null || true
done
# ... but the state directory (StateDirectory=), mounted where the unit names it.
mount -t tmpfs -o mode=0755 tmpfs /var/lib
mkdir -p {state}
mount --bind "$STATE" {state}
mount -o remount,bind,rw {state}
# PrivateTmp=, ProtectHome=
for d in /tmp /var/tmp /home /root /run/user; do
    if [ -d $d ]; then mount -t tmpfs -o mode=0755 tmpfs $d; fi
done
chmod 1777 /tmp /var/tmp
# PrivateDevices=: null, zero, full, random, urandom, tty only.
mount -t tmpfs -o mode=0755,nosuid tmpfs /dev
for n in null zero full random urandom tty; do
    touch /dev/$n
    mount --bind /mnt/dev/$n /dev/$n
done
umount -l /mnt
exec "$@"
""".replace("{state}", STATE_MOUNT).replace("{bin}", "/usr/local/bin")


def cmd_run(unit, state, assignments, strace_file):
    if os.geteuid() != 0:
        print("unit_sandbox: needs root for namespaces and mounts", file=sys.stderr)
        return SKIP
    for tool in ("unshare", "setpriv", "systemd-analyze"):
        if not shutil.which(tool):
            print(f"unit_sandbox: needs {tool}", file=sys.stderr)
            return SKIP
    try:
        import seccomp  # noqa: F401
    except ImportError:
        print("unit_sandbox: needs python3-seccomp", file=sys.stderr)
        return SKIP
    settings = parse_unit(unit)
    env = {"PATH": "/usr/bin:/bin"}
    for line in settings.get("Environment", []):
        for item in shlex.split(line):
            k, v = item.split("=", 1)
            env[k] = v
    for item in assignments:
        k, v = item.split("=", 1)
        env[k] = v
    binary = os.path.realpath(os.environ["GOUGE_SERVER_BINARY"])
    state = os.path.realpath(state)
    for sub in (d.split("/", 1)[1] for d in " ".join(settings.get("StateDirectory", [])).split()):
        os.makedirs(os.path.join(state, sub), exist_ok=True)
    for root, dirs, files in os.walk(state):
        for name in dirs + files:
            os.chown(os.path.join(root, name), SANDBOX_UID, SANDBOX_UID)
    os.chown(state, SANDBOX_UID, SANDBOX_UID)
    mode = int(settings.get("StateDirectoryMode", ["0755"])[-1], 8)
    for sub in os.listdir(state):
        if os.path.isdir(os.path.join(state, sub)):
            os.chmod(os.path.join(state, sub), mode)

    # System Python: python3-seccomp is a Debian package, and a venv in the
    # source tree would be hidden.
    python = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
    wrapper = [python, "/usr/local/bin/.unit-sandbox.py", "exec", "/usr/local/bin/.gouge-server.service",
               "--"]
    user = ["setpriv", f"--reuid={SANDBOX_UID}", f"--regid={SANDBOX_UID}", "--clear-groups",
            "--no-new-privs", "--bounding-set=-all", "--inh-caps=-all"]
    status = 0
    for key in ("ExecStartPre", "ExecStart"):
        for may_fail, argv in exec_lines(settings, key, env, binary):
            inner = user + wrapper + argv
            if key == "ExecStart" and strace_file:
                # strace traces from outside the filter: ptrace itself is denied inside.
                # Written inside the state directory, the one writable place.
                inner = ["strace", "-f", "-c", "-o", STATE_MOUNT + "/strace.txt"] + inner
            command = ["unshare", "--mount", "--ipc", "--uts", "--pid", "--fork", "--kill-child",
                       "sh", "-c", MOUNT_SCRIPT, "sandbox"] + inner
            calls = " ".join(sorted(allowed_calls(settings)))
            rc = subprocess.run(command, env=dict(env, STATE=state, BINARY=binary,
                                                  WRAPPER=os.path.realpath(__file__),
                                                  UNIT=os.path.realpath(unit),
                                                  **{CALLS_VARIABLE: calls})).returncode
            if key == "ExecStartPre" and rc != 0 and not may_fail:
                return rc
            status = rc
    if strace_file and os.path.exists(os.path.join(state, "strace.txt")):
        shutil.move(os.path.join(state, "strace.txt"), strace_file)
    return status


def main(argv):
    if len(argv) >= 3 and argv[0] == "exec" and "--" in argv:
        k = argv.index("--")
        return cmd_exec(argv[1], argv[k + 1:])
    if len(argv) >= 2 and argv[0] == "denied":
        return cmd_denied(argv[1], argv[2:])
    if len(argv) >= 3 and argv[0] == "run":
        rest, strace_file = argv[3:], None
        if "--strace" in rest:
            k = rest.index("--strace")
            strace_file = rest[k + 1]
            rest = rest[:k] + rest[k + 2:]
        return cmd_run(argv[1], argv[2], rest, strace_file)
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
