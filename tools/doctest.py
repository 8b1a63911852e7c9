#!/usr/bin/env python3
"""The shell blocks of the README and docs/*.md, run in order against the real binary.

    tools/doctest.py FILE...           run the marked blocks of FILEs, in order
    tools/doctest.py --check-help FILE the flags FILE names against the binary's --help
    tools/doctest.py --self-test       the fixtures (tools/doctest_fixtures/): good.md passes,
                                       every broken*.md fails as it should

Marking: a fenced block whose language is sh, bash, shell or console carries a second
word in its info string, and a block without one is an error:

    ```sh doctest                 run it
    ```sh doctest expect=409,404  run it; its curl calls may answer these statuses
    ```sh doctest serve           its last command is the console: started in the
                                  background for the blocks after it (its other lines
                                  run first, as in a doctest block)
    ```sh illustrative REASON     not run; REASON says why (required)

A doctest block runs in `bash -e -o pipefail -o allexport` in a scratch directory that
mirrors the repository's tracked top level by symlinks (so `server/profiles/…` resolves and a
default `--db feedtrack.db` is a fresh database of the run); variables and the working
directory carry over to the next block. The console listens on a free port: in every
block `localhost:8080` and `127.0.0.1:8080` become its address, and `cargo run --release
-p feedtrack --` and `target/release/feedtrack` become `feedtrack`, which is the binary
under test (FEEDTRACK_BIN, else the debug binary under CARGO_TARGET_DIR or target). A
block fails on a non-zero exit of any command, a `feedtrack` command failing even where
the shell would hide it (`export X=$(…)`), or a curl call answered with a status of 400
or more that the block does not expect. The console must stop cleanly on SIGTERM at the
end. The last line is `doctest: N passed, N failed`; the exit status is 1 on a failure.
DOCTEST_VERBOSE=1 prints every block's output.
"""

import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHELLS = {"sh", "bash", "shell", "console"}
FENCE = re.compile(r"^(\s*)(```+|~~~+)\s*(.*)$")
BLOCK_TIMEOUT_S = 60
SERVE_START_TIMEOUT_S = 30


def binary():
    if os.environ.get("FEEDTRACK_BIN"):
        return os.path.abspath(os.environ["FEEDTRACK_BIN"])
    target = os.environ.get("CARGO_TARGET_DIR") or os.path.join(REPO, "target")
    return os.path.abspath(os.path.join(target, "debug", "feedtrack"))


def tracked_top_level():
    """The repository's top-level entries under version control: not target/, out/ or
    a feedtrack.db, which a block must not touch."""
    files = subprocess.run(["git", "-C", REPO, "ls-files"], stdout=subprocess.PIPE,
                           check=True).stdout.decode().split("\n")
    return sorted({f.split("/")[0] for f in files if f})


class Block:
    def __init__(self, path, line, lang, mark, args, text):
        self.path, self.line, self.lang, self.mark, self.args, self.text = (
            path, line, lang, mark, args, text)

    def where(self):
        return f"{os.path.relpath(self.path, os.getcwd())}:{self.line}"


def blocks(path):
    """Every fenced block of a markdown file whose language is a shell: (line of the
    opening fence, 1-based) with its mark."""
    out = []
    lines = open(path, encoding="utf-8").read().split("\n")
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, info = m.group(2), m.group(3).split()
        start = i
        body = []
        i += 1
        while i < len(lines) and not lines[i].strip().startswith(fence):
            body.append(lines[i])
            i += 1
        i += 1
        if info and info[0] in SHELLS:
            mark = info[1] if len(info) > 1 else None
            out.append(Block(path, start + 1, info[0], mark, info[2:], "\n".join(body)))
    return out


def rewrite(text, address):
    text = re.sub(r"cargo run --release -p feedtrack --(?=\s)", "feedtrack", text)
    text = re.sub(r"(?<![\w/.])target/release/feedtrack\b", "feedtrack", text)
    if address:
        text = re.sub(r"\b(localhost|127\.0\.0\.1):8080\b", address, text)
    return text


CURL_SHIM = r"""#!/usr/bin/env bash
# doctest: curl as typed, and the HTTP status of its last answer checked.
headers=$(mktemp)
"$DOCTEST_REAL_CURL" -D "$headers" "$@"
rc=$?
status=$(grep -aE '^HTTP/' "$headers" | tail -1 | cut -d' ' -f2)
rm -f "$headers"
command="curl$(printf ' %q' "$@")"
# 23: the reader closed the pipe (`curl … | grep -q …`), the shell's to judge.
if [ $rc -ne 0 ]; then
    [ $rc -eq 23 ] || echo "$command → curl exit $rc${status:+, HTTP $status}" >> "$DOCTEST_FAILURES"
    exit $rc
fi
if [ -n "$status" ] && [ "$status" -ge 400 ] && [[ ",$DOCTEST_EXPECT," != *",$status,"* ]]; then
    echo "$command → HTTP $status" >> "$DOCTEST_FAILURES"
    exit 22
fi
exit 0
"""

FEEDTRACK_SHIM = r"""#!/usr/bin/env bash
# doctest: the binary under test; a failure is recorded even where the shell hides it.
"$DOCTEST_BIN" "$@"
rc=$?
if [ $rc -ne 0 ]; then
    echo "feedtrack$(printf ' %q' "$@") → exit $rc" >> "$DOCTEST_FAILURES"
fi
exit $rc
"""


class Runner:
    def __init__(self, bin_path):
        self.bin = bin_path
        self.work = tempfile.mkdtemp(prefix="feedtrack-doctest-")
        self.scratch = os.path.join(self.work, "scratch")
        self.shims = os.path.join(self.work, "bin")
        os.makedirs(self.scratch)
        os.makedirs(self.shims)
        for name in tracked_top_level():
            os.symlink(os.path.join(REPO, name), os.path.join(self.scratch, name))
        for name, text in (("curl", CURL_SHIM), ("feedtrack", FEEDTRACK_SHIM)):
            p = os.path.join(self.shims, name)
            with open(p, "w") as f:
                f.write(text)
            os.chmod(p, 0o755)
        self.state = os.path.join(self.work, "state.sh")
        with open(self.state, "w") as f:
            f.write(f"cd {shlex.quote(self.scratch)}\n")
        self.failures_file = os.path.join(self.work, "failures")
        self.env = dict(os.environ)
        self.env.update({
            "PATH": self.shims + os.pathsep + os.environ.get("PATH", ""),
            "DOCTEST_REAL_CURL": shutil.which("curl") or "curl",
            "DOCTEST_BIN": self.bin,
            "DOCTEST_FAILURES": self.failures_file,
            "HOME": self.scratch,
        })
        self.env.pop("TOKEN", None)
        self.address = None
        self.serve = None
        self.passed = 0
        self.failed = 0
        self.report = []

    def fail(self, block, message):
        self.failed += 1
        print(f"FAIL {block.where()}: {message}", flush=True)

    def run_shell(self, block, text):
        """Runs `text` in the carried-over shell state: (exit status, failing line in the
        file or None, the commands recorded as failing, output)."""
        prelude = [
            f"source {shlex.quote(self.state)}",
            "set -e -o pipefail -o allexport",
            f"trap 'echo $LINENO > {shlex.quote(self.work)}/errline' ERR",
            f"trap '{{ export -p; echo \"cd $(printf %q \"$PWD\")\"; }} > {shlex.quote(self.state)}.new' EXIT",
        ]
        script = "\n".join(prelude) + "\n" + text + "\n"
        offset = len(prelude)
        for p in (self.failures_file, os.path.join(self.work, "errline"), self.state + ".new"):
            if os.path.exists(p):
                os.remove(p)
        env = dict(self.env)
        env["DOCTEST_EXPECT"] = ",".join(
            a.split("=", 1)[1] for a in block.args if a.startswith("expect="))
        try:
            p = subprocess.run(["bash", "-c", script], env=env, cwd=self.scratch,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               timeout=BLOCK_TIMEOUT_S, stdin=subprocess.DEVNULL)
            rc, output = p.returncode, p.stdout.decode(errors="replace")
        except subprocess.TimeoutExpired as e:
            rc, output = "timeout", (e.stdout or b"").decode(errors="replace")
        errline = None
        try:
            n = int(open(os.path.join(self.work, "errline")).read().strip())
            errline = block.line + (n - offset)
        except (OSError, ValueError):
            pass
        recorded = []
        if os.path.exists(self.failures_file):
            recorded = [l for l in open(self.failures_file).read().splitlines() if l]
        if os.path.exists(self.state + ".new"):
            # Read-only bash variables cannot be re-declared: keep only the plain ones.
            kept = [l for l in open(self.state + ".new").read().splitlines()
                    if not re.match(r"declare -[a-zA-Z]*r|declare -x DOCTEST_", l)]
            with open(self.state, "w") as f:
                f.write("\n".join(kept) + "\n")
        return rc, errline, recorded, output

    def run_block(self, block):
        text = rewrite(block.text, self.address)
        serve = block.mark == "doctest" and "serve" in block.args
        console = None
        if serve:
            lines = [l for l in text.split("\n") if l.strip() and not l.strip().startswith("#")]
            if not lines:
                return self.fail(block, "a serve block with no command")
            console = lines[-1]
            text = "\n".join(lines[:-1])
        if text.strip():
            rc, errline, recorded, output = self.run_shell(block, text)
            if os.environ.get("DOCTEST_VERBOSE"):
                print("    " + output.rstrip().replace("\n", "\n    "), flush=True)
            if rc != 0 or recorded:
                detail = "; ".join(recorded) or f"exit {rc}"
                at = f" (line {errline})" if errline else ""
                self.fail(block, f"{detail}{at}")
                tail = "\n".join(output.rstrip().split("\n")[-8:])
                if tail:
                    print("    " + tail.replace("\n", "\n    "), flush=True)
                return
        if console:
            if not self.start_console(block, console):
                return
        self.passed += 1
        print(f"ok   {block.where()}", flush=True)

    def start_console(self, block, command):
        self.stop_console()
        words = shlex.split(command.split(" #")[0])
        if not words or words[0] != "feedtrack" or "serve" not in words:
            self.fail(block, f"a serve block's last command must be `feedtrack serve …`: {command}")
            return False
        args = words[1:]
        if "--listen" in args:
            args[args.index("--listen") + 1] = "127.0.0.1:0"
        else:
            args += ["--listen", "127.0.0.1:0"]
        log = os.path.join(self.work, "serve.out")
        err = os.path.join(self.work, "serve.err")
        self.serve = subprocess.Popen([self.bin] + args, cwd=self.scratch, env=self.env,
                                      stdout=open(log, "w"), stderr=open(err, "w"),
                                      stdin=subprocess.DEVNULL)
        self.serve_block = block
        deadline = time.time() + SERVE_START_TIMEOUT_S
        while time.time() < deadline:
            m = re.search(r"serving http://([^/ ]+)/", open(log).read())
            if m:
                self.address = m.group(1)
                print(f"     console {' '.join(args)} at {self.address}", flush=True)
                return True
            if self.serve.poll() is not None:
                break
            time.sleep(0.1)
        tail = open(err).read()[-1500:]
        self.fail(block, f"the console did not start: {command}\n{tail}")
        self.stop_console(check=False)
        return False

    def stop_console(self, check=True):
        if not self.serve:
            return
        self.serve.send_signal(signal.SIGTERM)
        try:
            rc = self.serve.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.serve.kill()
            rc = "killed after 30 s"
        if check and rc != 0:
            tail = open(os.path.join(self.work, "serve.err")).read()[-1500:]
            self.fail(self.serve_block, f"the console did not stop cleanly on SIGTERM: exit {rc}\n{tail}")
        self.serve = None
        self.address = None

    def run(self, files):
        started = time.time()
        try:
            for path in files:
                run = illustrative = 0
                for block in blocks(path):
                    if block.mark == "doctest":
                        run += 1
                        self.run_block(block)
                    elif block.mark == "illustrative":
                        illustrative += 1
                        if not block.args:
                            self.fail(block, "an illustrative block without its reason")
                    else:
                        self.fail(block, f"a ```{block.lang} block marked neither doctest nor "
                                         f"illustrative ({block.mark!r})")
                self.report.append(f"{os.path.relpath(path, os.getcwd())}: {run} run, "
                                   f"{illustrative} illustrative")
        finally:
            self.stop_console()
            shutil.rmtree(self.work, ignore_errors=True)
        for line in self.report:
            print(f"doctest: {line}")
        print(f"doctest: {time.time() - started:.1f} s")
        print(f"doctest: {self.passed} passed, {self.failed} failed")
        return 1 if self.failed else 0


# --- --check-help ------------------------------------------------------------------------

OTHER_TOOLS_FLAGS = {
    # cargo
    "release", "locked", "workspace", "all-targets", "no-run", "test", "ignored",
    "nocapture", "open", "bench", "all", "check", "features",
    # docker
    "cap-add", "network", "name", "cpu-rt-runtime",
    # npm
    "no-audit", "no-fund",
}


def help_tree(bin_path, path=()):
    """{subcommand path: set of long options} for the binary and every subcommand."""
    text = subprocess.run([bin_path, *path, "--help"], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, check=True).stdout.decode()
    tree = {path: set(re.findall(r"^\s+(?:-\w, )?--([a-z0-9][a-z0-9-]*)", text, re.M))}
    section = None
    for line in text.split("\n"):
        if re.match(r"^\S.*:$", line):
            section = line[:-1]
            continue
        m = re.match(r"^  ([a-z][a-z0-9-]*)\s", line)
        if section == "Commands" and m and m.group(1) != "help":
            tree.update(help_tree(bin_path, path + (m.group(1),)))
    return tree


def command_flags(text):
    """(subcommand words, [long flags]) for each `feedtrack …` command of a shell text."""
    text = re.sub(r"\\\n", " ", rewrite(text, None))
    for line in text.split("\n"):
        words = line.split()
        for i, w in enumerate(words):
            if w != "feedtrack":
                continue
            # `-p feedtrack` (cargo), `-t feedtrack`, `--network feedtrack` and the image
            # name before the command (docker) are not the command.
            if i > 0 and words[i - 1] in ("-p", "-t", "--name", "--network"):
                continue
            if i + 1 < len(words) and words[i + 1] == "feedtrack":
                continue
            rest = []
            for w2 in words[i + 1:]:
                if w2 in ("#", "|", "&", "&&", ";", "||") or w2.startswith("#"):
                    break
                rest.append(w2.strip("[]"))
            yield rest


def check_help(files, bin_path):
    tree = help_tree(bin_path)
    every = set().union(*tree.values())
    problems = []
    for path in files:
        text = open(path, encoding="utf-8").read()
        rel = os.path.relpath(path, os.getcwd())
        for flag in sorted(set(re.findall(r"(?<![\w-])--([a-z][a-z0-9-]*)", text))):
            if flag not in every and flag not in OTHER_TOOLS_FLAGS:
                problems.append(f"{rel}: `--{flag}` is in no `feedtrack … --help`")
        for block in blocks(path):
            for words in command_flags(block.text):
                sub = ()
                for w in words:
                    if sub + (w,) in tree:
                        sub += (w,)
                    elif not w.startswith("-"):
                        break
                for w in words:
                    m = re.match(r"--([a-z][a-z0-9-]*)", w)
                    if m and m.group(1) not in tree[sub] and m.group(1) != "help":
                        problems.append(f"{block.where()}: `feedtrack {' '.join(sub)}` has no "
                                        f"`--{m.group(1)}`")
        for sub in tree:
            if not sub:
                continue
            words = r"\s+".join(map(re.escape, sub))
            if not re.search(rf"(feedtrack|--)\s+{words}\b", text):
                problems.append(f"{rel}: the subcommand `feedtrack {' '.join(sub)}` of --help "
                                f"is not named")
    for p in problems:
        print(f"FAIL {p}")
    count = sum(len(v) for v in tree.values())
    print(f"doctest: --help: {len(tree)} commands, {count} options; "
          f"{len(problems)} problems")
    return 1 if problems else 0


# --- --self-test -------------------------------------------------------------------------

def self_test(bin_path):
    fixtures = os.path.join(REPO, "tools", "doctest_fixtures")
    me = os.path.abspath(__file__)
    env = dict(os.environ, FEEDTRACK_BIN=bin_path)
    ok = True
    for name, mode, want_rc, want in (
        ("good.md", [], 0, r"^doctest: [1-9]\d* passed, 0 failed$"),
        ("broken.md", [], 1, r"^FAIL .*broken\.md:\d+: curl .* → HTTP 401"),
        ("broken_unmarked.md", [], 1, r"^FAIL .*broken_unmarked\.md:\d+: a ```sh block marked neither"),
        ("broken_help.md", ["--check-help"], 1, r"has no `--no-such-flag`"),
    ):
        p = subprocess.run([sys.executable, me, *mode, os.path.join(fixtures, name)], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        out = p.stdout.decode(errors="replace")
        good = p.returncode == want_rc and re.search(want, out, re.M)
        ok = ok and bool(good)
        line = next((l for l in out.split("\n") if re.search(want, l)), out.strip().split("\n")[-1])
        print(f"doctest: self-test {name}: exit {p.returncode} (want {want_rc}): "
              f"{'ok' if good else 'WRONG'}: {line}")
        if not good:
            print("    " + out.rstrip().replace("\n", "\n    "))
    return 0 if ok else 1


def main(argv):
    bin_path = binary()
    if not os.access(bin_path, os.X_OK):
        print(f"doctest: no binary at {bin_path} (cargo test -p feedtrack --no-run --test cli)")
        return 2
    if argv[:1] == ["--self-test"]:
        return self_test(bin_path)
    if argv[:1] == ["--check-help"]:
        return check_help(argv[1:], bin_path)
    if not argv or argv[0].startswith("-"):
        print(__doc__)
        return 2
    return Runner(bin_path).run(argv)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
