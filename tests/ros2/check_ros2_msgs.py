#!/usr/bin/env python3
"""Checks the ROS 2 package ros2/liftmpc against idl/liftmpc.idl (ctest ros2_msgs).

  check_ros2_msgs.py IDL PACKAGE_DIR               check; exit 1 naming every difference
  check_ros2_msgs.py IDL PACKAGE_DIR --self-test   also: mutated copies of the package must fail

For every @final struct of the IDL there must be exactly one file msg/<Struct>.msg or
msg/<Struct>.idl (ROS 2 IDL form), listed in the package's rosidl_generate_interfaces, with
the same fields in the same order, each of the mapped type and the mapped name:
  names: lower case (Vx_N -> vx_n, U -> u), the IDL escape _sequence -> sequence_number;
  types: long -> int32, long long -> int64, unsigned long long -> uint64, double -> float64
         (.idl form: double), string -> string, a struct -> the message of that struct,
         sequence<T> -> T[] (.idl form: sequence<T>).
A struct with an @key member must be an .idl file with @key on the same member (a .msg
cannot carry a key, and Fast DDS never matches keyed with unkeyed endpoints). Every IDL
constant must be a constant of its message (SCHEME_* IntegratorSettings, MODE_*
SolverOptions, SOLVE_* RtiSolution, OCP_* OcpStatus, MAX_ID_LENGTH OcpDefinition), same
value; the package must be named liftmpc (the DDS type names of --ros2-names).
Nothing here is shared with the code that wrote the files: two independent readings.
"""
import os
import re
import shutil
import sys
import tempfile

CONST_HOME = [("SCHEME_", "IntegratorSettings"), ("MODE_", "SolverOptions"), ("SOLVE_", "RtiSolution"),
              ("OCP_", "OcpStatus"), ("MAX_ID_LENGTH", "OcpDefinition")]
PRIMITIVE = {"long": "int32", "long long": "int64", "unsigned long long": "uint64", "double": "float64",
             "string": "string"}
ROS_IDL_PRIMITIVE = {"int32": "int32", "int64": "int64", "uint64": "uint64", "double": "float64",
                     "string": "string"}


def strip_comments(text, line_comment):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S) if line_comment == "//" else text
    return "\n".join(l.split(line_comment, 1)[0] for l in text.splitlines())


class Field:
    def __init__(self, name, base, is_seq, key):
        self.name, self.base, self.is_seq, self.key = name, base, is_seq, key

    def __repr__(self):
        return "%s%s %s%s" % (self.base, "[]" if self.is_seq else "", self.name, " (key)" if self.key else "")


def parse_member(decl, where):
    """'@key sequence<double> x0' -> Field (types as written)."""
    decl = " ".join(decl.split())
    key = False
    if decl.startswith("@key "):
        key, decl = True, decl[5:]
    m = re.fullmatch(r"sequence\s*<\s*([\w: ]+?)\s*>\s+(\w+)", decl)
    if m:
        return Field(m.group(2), m.group(1), True, key)
    m = re.fullmatch(r"([\w: ]+?)\s+(\w+)", decl)
    if not m:
        raise ValueError("%s: cannot read the member '%s'" % (where, decl))
    return Field(m.group(2), m.group(1), False, key)


def parse_liftmpc_idl(path):
    text = strip_comments(open(path).read(), "//")
    consts = {n: int(v) for n, v in re.findall(r"const\s+long\s+(\w+)\s*=\s*(-?\d+)\s*;", text)}
    structs = {}
    for name, body in re.findall(r"@final\s+struct\s+(\w+)\s*\{(.*?)\}\s*;", text, flags=re.S):
        members = [m for m in body.split(";") if m.strip()]
        structs[name] = [parse_member(m, "%s: %s" % (path, name)) for m in members]
    if not structs:
        raise ValueError(path + ": no @final struct found")
    return consts, structs


def parse_msg(path):
    fields, consts = [], {}
    for n, line in enumerate(strip_comments(open(path).read(), "#").splitlines(), 1):
        line = line.strip()
        if not line:
            continue
        m = re.fullmatch(r"(\w+)\s+([A-Z][A-Z0-9_]*)\s*=\s*(-?\d+)", line)
        if m:
            consts[m.group(2)] = (m.group(1), int(m.group(3)))
            continue
        m = re.fullmatch(r"([\w/]+)(\[\])?\s+(\w+)", line)
        if not m:
            raise ValueError("%s:%d: cannot read '%s'" % (path, n, line))
        fields.append(Field(m.group(3), m.group(1), m.group(2) is not None, False))
    return fields, consts


def parse_ros_idl(path, struct):
    text = strip_comments(open(path).read(), "//")
    text = re.sub(r"#include\s+\"[^\"]+\"", "", text)
    m = re.search(r"module\s+liftmpc\s*\{\s*module\s+msg\s*\{(.*)\}\s*;\s*\}\s*;\s*$", text, flags=re.S)
    if not m:
        raise ValueError(path + ": expected 'module liftmpc { module msg { ... }; };'")
    inner = m.group(1)
    consts = {}
    cm = re.search(r"module\s+%s_Constants\s*\{(.*?)\}\s*;" % struct, inner, flags=re.S)
    if cm:
        for t, n, v in re.findall(r"const\s+(\w+)\s+(\w+)\s*=\s*(-?\d+)\s*;", cm.group(1)):
            consts[n] = (t, int(v))
        inner = inner[:cm.start()] + inner[cm.end():]
    sm = re.search(r"struct\s+(\w+)\s*\{(.*?)\}\s*;", inner, flags=re.S)
    if not sm or sm.group(1) != struct:
        raise ValueError("%s: expected struct %s" % (path, struct))
    fields = []
    for decl in sm.group(2).split(";"):
        if decl.strip():
            f = parse_member(decl, path)
            if f.base.startswith("liftmpc::msg::"):
                f.base = f.base[len("liftmpc::msg::"):]
            elif f.base in ROS_IDL_PRIMITIVE:
                f.base = ROS_IDL_PRIMITIVE[f.base]
            else:
                raise ValueError("%s: member %s: type '%s' is not a ROS 2 IDL type used here" % (path, f.name, f.base))
            fields.append(f)
    return fields, consts


def expected_name(idl_name):
    return "sequence_number" if idl_name == "_sequence" else idl_name.lower()


def expected_type(idl_base, structs):
    if idl_base in structs:
        return idl_base
    if idl_base not in PRIMITIVE:
        raise ValueError("IDL type '%s' has no ROS 2 mapping here" % idl_base)
    return PRIMITIVE[idl_base]


def check(idl_path, pkg):
    errors = []
    consts, structs = parse_liftmpc_idl(idl_path)
    msg_dir = os.path.join(pkg, "msg")
    files = sorted(os.listdir(msg_dir)) if os.path.isdir(msg_dir) else []
    cmake = open(os.path.join(pkg, "CMakeLists.txt")).read() if os.path.exists(os.path.join(pkg, "CMakeLists.txt")) else ""
    listed = set(re.findall(r"\"(msg/\w+\.(?:msg|idl))\"", cmake))
    pkg_xml = open(os.path.join(pkg, "package.xml")).read() if os.path.exists(os.path.join(pkg, "package.xml")) else ""
    if not re.search(r"<name>\s*liftmpc\s*</name>", pkg_xml):
        errors.append("package.xml: the package must be named liftmpc (DDS type names liftmpc::msg::dds_::X_)")
    if "rosidl_interface_packages" not in pkg_xml:
        errors.append("package.xml: not a member of rosidl_interface_packages")
    known = {s + ext for s in structs for ext in (".msg", ".idl")}
    for f in files:
        if f not in known:
            errors.append("msg/%s: no struct of that name in %s" % (f, idl_path))
        elif "msg/" + f not in listed:
            errors.append("msg/%s is not listed in CMakeLists.txt's rosidl_generate_interfaces" % f)
    for l in sorted(listed):
        if l[4:] not in files:
            errors.append("CMakeLists.txt lists %s, which does not exist" % l)
    ros_consts = {}
    for name, idl_fields in structs.items():
        have = [f for f in (name + ".msg", name + ".idl") if f in files]
        if len(have) != 1:
            errors.append("struct %s: expected exactly one of msg/%s.msg, msg/%s.idl, found %s" % (name, name, name, have or "none"))
            continue
        path = os.path.join(msg_dir, have[0])
        try:
            fields, cs = parse_msg(path) if have[0].endswith(".msg") else parse_ros_idl(path, name)
        except ValueError as e:
            errors.append(str(e))
            continue
        ros_consts[name] = cs
        keyed = any(f.key for f in idl_fields)
        if keyed and have[0].endswith(".msg"):
            errors.append("%s: struct %s has an @key member: it must be an .idl file with @key" % (have[0], name))
        if len(fields) != len(idl_fields):
            errors.append("%s: %d fields, idl/liftmpc.idl's %s has %d" % (have[0], len(fields), name, len(idl_fields)))
        for i, (f, g) in enumerate(zip(fields, idl_fields)):
            try:
                want_t = expected_type(g.base, structs)
            except ValueError as e:
                errors.append("%s: %s" % (name, e))
                continue
            want = Field(expected_name(g.name), want_t, g.is_seq, g.key)
            if (f.name, f.base, f.is_seq, f.key) != (want.name, want.base, want.is_seq, want.key):
                errors.append("%s: field %d is '%r', expected '%r' (idl: %r)" % (have[0], i + 1, f, want, g))
    for c, v in consts.items():
        home = next((h for p, h in CONST_HOME if c.startswith(p)), None)
        if home is None:
            errors.append("constant %s of %s has no message assigned (update CONST_HOME here)" % (c, idl_path))
            continue
        got = ros_consts.get(home, {}).get(c)
        if got is None:
            errors.append("%s: constant %s (= %d) missing" % (home, c, v))
        elif got != ("int32", v):
            errors.append("%s: constant %s is %s %d, expected int32 %d" % (home, c, got[0], got[1], v))
    for home, cs in ros_consts.items():
        for c in cs:
            if c not in consts:
                errors.append("%s: constant %s is not in %s" % (home, c, idl_path))
    return errors, len(structs)


def self_test(idl_path, pkg):
    """Each mutation of a copy of the package (or of the IDL) must be reported."""
    mutations = [
        ("two fields swapped", "msg/CostDefinition.msg", lambda t: t.replace("Matrix vx\nMatrix vu", "Matrix vu\nMatrix vx")),
        ("a type changed", "msg/RtiSolution.idl", lambda t: t.replace("int32 status;", "int64 status;")),
        ("a field dropped", "msg/SolveStatistics.msg", lambda t: t.replace("float64 cost\n", "")),
        ("the key dropped", "msg/StateEstimate.idl", lambda t: t.replace("@key string ocp_id;", "string ocp_id;")),
        ("a constant changed", "msg/OcpStatus.idl", lambda t: t.replace("OCP_FAILED = 3", "OCP_FAILED = 4")),
        ("a field renamed", "msg/OcpDefinition.idl", lambda t: t.replace("double ts;", "double sample_time;")),
        ("a field added to the IDL only", "IDL", lambda t: t.replace("  long hot_standby;", "  long hot_standby;\n  double extra;")),
    ]
    failures = []
    for what, rel, mutate in mutations:
        tmp = tempfile.mkdtemp(prefix="ros2_msgs_self_test_")
        try:
            p = os.path.join(tmp, "pkg")
            shutil.copytree(pkg, p)
            idl = os.path.join(tmp, "liftmpc.idl")
            shutil.copy(idl_path, idl)
            target = idl if rel == "IDL" else os.path.join(p, rel)
            before = open(target).read()
            after = mutate(before)
            if after == before:
                failures.append("self-test '%s': the mutation did not apply (%s changed?)" % (what, rel))
                continue
            open(target, "w").write(after)
            errs, _ = check(idl, p)
            if not errs:
                failures.append("self-test '%s' in %s: not detected" % (what, rel))
            else:
                print("self-test '%s': detected (%s)" % (what, errs[0]))
        finally:
            shutil.rmtree(tmp)
    return failures


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    idl_path, pkg = sys.argv[1], sys.argv[2]
    errors, n = check(idl_path, pkg)
    for e in errors:
        print("ros2_msgs: " + e)
    if "--self-test" in sys.argv[3:]:
        fails = self_test(idl_path, pkg)
        for f in fails:
            print("ros2_msgs: " + f)
        errors += fails
    if errors:
        return 1
    print("ros2_msgs: %d structs of %s match %s" % (n, idl_path, pkg))
    return 0


if __name__ == "__main__":
    sys.exit(main())
