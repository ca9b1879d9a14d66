"""Where an ensemble listens and whom it talks to: a local cluster on the loopback only, a TLS scheduler.

The local cluster of ``landlab-avalanche ensemble`` is run as a user runs it (a child process) and its
sockets, and those of its worker processes, are read while the members run (psutil, which dask
needs anyway); the default cluster is checked in this process too, for a dashboard it must not serve.
A TLS scheduler and worker are started here with certificates made here (a throw-away CA, with
``cryptography``), the ensemble is run over it and compared with the serial one, and clients without
TLS or with a certificate of another CA are refused. Every option and [ensemble] key that cannot
work is refused in one line before anything starts.
"""
import datetime
import http.client
import ipaddress
import math
import os
import shutil
import subprocess
import sys
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import shapefile
import xarray as xr
from landlab import RasterModelGrid

from landlab_avalanche import ensemble
from landlab_avalanche.cli import main
from landlab_avalanche.config import check_config, dump_config
from landlab_avalanche.io import write_raster

distributed = pytest.importorskip("distributed")

CELL = 5.0
#: Voellmy mu of the members: 8 runs of a fraction of a second each on the small plane below
MUS = [0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5]


def _files(directory):
    """A 35 deg plane onto flat ground (x >= 100 m), 20 x 36 nodes of 5 m, and a 5 x 7 node polygon release."""
    grid = RasterModelGrid((20, 36), xy_spacing=CELL)
    z = 300.0 + math.tan(math.radians(35.0)) * np.maximum(100.0 - grid.x_of_node, 0.0)
    grid.add_field("topographic__elevation", z, at="node")
    write_raster(grid, "topographic__elevation", directory / "dem.asc")
    with shapefile.Writer(str(directory / "release.shp"), shapeType=shapefile.POLYGON) as w:
        w.field("thickness", "N", decimal=3)
        w.poly([[(12.0, 32.0), (12.0, 63.0), (33.0, 63.0), (33.0, 32.0), (12.0, 32.0)]])
        w.record(1.0)


RAW = {
    "dem": {"path": "dem.asc"},
    "release": {"polygons": "release.shp"},
    "physics": {"basal_friction": "voellmy"},
    "run": {"max_time": 30.0},
    "output": {"directory": "out"},
}


def _run_file(directory, name="e.toml", mus=MUS, table=""):
    """A run file with a [vary] table of ``mus`` (and an [ensemble] table if given) in ``directory``."""
    path = directory / name
    path.write_text(dump_config(RAW) + f"\n[vary]\nvoellmy_mu = {list(mus)}\n" + table)
    return path


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    """(config, members, directory) of the 8-member ensemble."""
    directory = tmp_path_factory.mktemp("security")
    _files(directory)
    config = check_config(RAW, base=str(directory))
    return config, [{"voellmy_mu": mu} for mu in MUS], directory


@pytest.fixture(scope="module")
def serial(case):
    config, members, _ = case
    return ensemble.run_ensemble(config, members, scheduler="serial")


def _without_times(ds):
    """The dataset without what depends on the machine's speed (wall times)."""
    ds = ds.drop_vars("wall_time")
    ds.attrs.pop("ensemble_wall_time")
    return ds


# ------------------------------------------------------------------ throw-away certificates

def _write_pki(directory):
    """A CA and the certificates it signs, as PEM files in ``directory``: {name: path}.

    ``ca``; ``cluster`` and ``cluster_key`` (the scheduler's and the workers'), ``client`` and
    ``client_key``; all for 127.0.0.1 and localhost, valid for a day, EC P-256 keys.
    """
    x509 = pytest.importorskip("cryptography.x509")
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    def name(common_name):
        return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])

    now = datetime.datetime.now(datetime.timezone.utc)

    def certificate(subject, key, issuer, issuer_key, ca):
        builder = (x509.CertificateBuilder().subject_name(name(subject)).issuer_name(name(issuer))
                   .public_key(key.public_key()).serial_number(x509.random_serial_number())
                   .not_valid_before(now - datetime.timedelta(minutes=5))
                   .not_valid_after(now + datetime.timedelta(days=1))
                   .add_extension(x509.BasicConstraints(ca=ca, path_length=None), critical=True))
        if not ca:
            builder = builder.add_extension(x509.SubjectAlternativeName(
                [x509.DNSName("localhost"), x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]), critical=False)
        return builder.sign(issuer_key, hashes.SHA256())

    directory.mkdir(parents=True, exist_ok=True)
    paths = {}

    def write(label, data):
        paths[label] = str(directory / f"{label}.pem")
        with open(paths[label], "wb") as f:
            f.write(data)

    ca_key = ec.generate_private_key(ec.SECP256R1())
    write("ca", certificate(f"test CA {directory.name}", ca_key, f"test CA {directory.name}", ca_key, True)
          .public_bytes(serialization.Encoding.PEM))
    for who in ("cluster", "client"):
        key = ec.generate_private_key(ec.SECP256R1())
        write(who, certificate(who, key, f"test CA {directory.name}", ca_key, False)
              .public_bytes(serialization.Encoding.PEM))
        write(f"{who}_key", key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                              serialization.NoEncryption()))
    write("client_key_encrypted", key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                                    serialization.BestAvailableEncryption(b"secret")))
    return paths


@pytest.fixture(scope="module")
def pki(tmp_path_factory):
    """The certificates of the cluster's CA."""
    return _write_pki(tmp_path_factory.mktemp("pki") / "ours")


@pytest.fixture(scope="module")
def stranger(tmp_path_factory):
    """The certificates of another CA, which the cluster does not trust."""
    return _write_pki(tmp_path_factory.mktemp("pki") / "theirs")


@pytest.fixture(scope="module")
def tls_cluster(pki):
    """A scheduler and one worker process that speak TLS only, on 127.0.0.1, trusting ``pki``'s CA."""
    security = distributed.Security(
        tls_ca_file=pki["ca"], tls_scheduler_cert=pki["cluster"], tls_scheduler_key=pki["cluster_key"],
        tls_worker_cert=pki["cluster"], tls_worker_key=pki["cluster_key"],
        tls_client_cert=pki["cluster"], tls_client_key=pki["cluster_key"], require_encryption=True)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  protocol="tls://", security=security, dashboard_address="127.0.0.1:0",
                                  scheduler_kwargs={"dashboard": False}, env={"OMP_NUM_THREADS": "1"}) as cluster:
        assert cluster.scheduler_address.startswith("tls://127.0.0.1:")
        yield cluster


@pytest.fixture
def short_connect():
    """Connections that fail give up after 5 s, not dask's 30 s."""
    import dask

    with dask.config.set({"distributed.comm.timeouts.connect": "5s"}):
        yield


# ------------------------------------------------------------------ the local cluster: loopback only

def _is_loopback(ip):
    address = ipaddress.ip_address(ip.split("%")[0])
    if address.version == 6 and address.ipv4_mapped is not None:
        address = address.ipv4_mapped
    return address.is_loopback


def _inet_sockets(process):
    """The TCP and UDP sockets (v4 and v6) of a psutil.Process."""
    read = getattr(process, "net_connections", None) or process.connections  # psutil < 6: connections
    return read(kind="inet")


#: HTTP to this machine's own ports, never through a proxy set in the environment
_DIRECT = urllib.request.build_opener(urllib.request.ProxyHandler({}))


def _get(port, path, timeout):
    return _DIRECT.open(f"http://127.0.0.1:{port}{path}", timeout=timeout)


def _status_of(port):
    """The HTTP status of GET /status on 127.0.0.1:port, or None where no HTTP server answers in 2 s."""
    try:
        with _get(port, "/status", timeout=2) as answer:
            return answer.status
    except urllib.error.HTTPError as error:
        return error.code
    except (OSError, ValueError, http.client.HTTPException):  # a dask comm port: no HTTP answer (its handshake)
        return None


@pytest.mark.timeout(120)
def test_the_command_s_local_cluster_listens_on_the_loopback_only(case, tmp_path):
    """The command on its own two-worker cluster with --dashboard, as a user runs it: at its first line of
    progress the worker processes are paused (SIGSTOP), so that the ensemble cannot end, and the sockets of
    the command and of every process it started are read. Every one is on 127.0.0.1 (listening ones and
    connections, both ends); each worker process listens; of the command's own ports, the printed link's
    serves the dashboard and no other does. Then the workers go on and the ensemble ends as usual."""
    psutil = pytest.importorskip("psutil")
    pytest.importorskip("bokeh")
    _, _, directory = case
    toml = _run_file(directory, "listen.toml")
    command = [sys.executable, "-m", "landlab_avalanche", "ensemble", str(toml), "--workers", "2", "--progress",
               "--dashboard", "--out", str(tmp_path / "e.nc")]
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    root = psutil.Process(child.pid)
    started = []
    try:
        lines = []
        for line in child.stderr:
            lines.append(line)
            if line.startswith("members "):  # the first line of progress: a member is done, 7 or fewer to go
                break
        assert lines and lines[-1].startswith("members ") and " / 8 done" in lines[-1], lines
        assert not lines[-1].startswith("members 8 / 8"), lines
        started = root.children(recursive=True)
        workers = [p for p in started if _inet_sockets(p)]
        for worker in workers:
            worker.suspend()
        try:
            sockets = [(p.pid, c) for p in (root, *started) for c in _inet_sockets(p)]
            listening = [(pid, c.laddr) for pid, c in sockets if c.status == psutil.CONN_LISTEN]
            ports = [addr.port for pid, addr in listening if pid == child.pid]  # the paused workers cannot answer
            with ThreadPoolExecutor(len(ports)) as pool:  # at once: dask's comm ports do not answer HTTP
                status = dict(zip(ports, pool.map(_status_of, ports)))
        finally:
            for worker in workers:
                worker.resume()
        out, err = child.communicate(timeout=90)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait(timeout=30)
        for process in started:  # what the command started, by its own ids, if it outlived the command
            try:
                process.kill()
            except psutil.NoSuchProcess:
                pass
    assert child.returncode == 0, "".join(lines) + err
    assert "8 members (0 failed)" in out
    outside = [(pid, c.laddr, c.raddr) for pid, c in sockets
               if not _is_loopback(c.laddr.ip) or (c.raddr and not _is_loopback(c.raddr.ip))]
    assert not outside, f"sockets off the loopback: {outside}"
    assert len(workers) == 2
    assert {pid for pid, _ in listening} == {child.pid, *(w.pid for w in workers)}  # the workers listen too
    assert all(addr.ip == "127.0.0.1" for _, addr in listening)
    assert len(listening) == 2 + 3 * len(workers)  # as the docs' ensembles page says: scheduler, HTTP; nanny, worker, HTTP each
    link = [line for line in lines if "dashboard" in line]
    assert len(link) == 1, lines
    url = link[0].split("dashboard ")[1].split()[0]
    assert url.startswith("http://127.0.0.1:") and url.endswith("/status"), url
    port = int(url.split(":")[2].split("/")[0])
    assert [p for p, code in status.items() if code == 200] == [port], status


@pytest.mark.timeout(60)
def test_by_default_the_local_cluster_serves_no_dashboard(case, capsys):
    """The cluster run_ensemble starts by default (here with one worker): no link printed, its scheduler,
    worker and nanny on 127.0.0.1, and the scheduler's HTTP server, on 127.0.0.1 too, answers /health but
    has no /status page. Its sockets are those this process and the worker opened that were not there before."""
    psutil = pytest.importorskip("psutil")
    me = psutil.Process()
    before = {(c.laddr, c.raddr) for c in _inet_sockets(me)}
    client, closing = ensemble._client("local", 1)
    try:
        scheduler = closing[-1].scheduler
        (worker_pid,) = client.run(os.getpid).values()
        sockets = [c for c in _inet_sockets(me) if (c.laddr, c.raddr) not in before]
        sockets += _inet_sockets(psutil.Process(worker_pid))
        http = scheduler.http_server.port
        with _get(http, "/health", timeout=5) as answer:
            health = answer.read()
        dashboard = _status_of(http)
        addresses = [scheduler.address, *client.scheduler_info()["workers"]]
    finally:
        for thing in closing:
            thing.close()
    assert "dashboard" not in capsys.readouterr().err
    assert health == b"ok" and dashboard == 404
    assert all(a.startswith("tcp://127.0.0.1:") for a in addresses), addresses
    listening = [c.laddr for c in sockets if c.status == psutil.CONN_LISTEN]
    assert http in [a.port for a in listening]
    assert len(listening) >= 4  # the scheduler, its HTTP server, the nanny, the worker (and its HTTP server)
    outside = [(c.laddr, c.raddr) for c in sockets
               if not _is_loopback(c.laddr.ip) or (c.raddr and not _is_loopback(c.raddr.ip))]
    assert not outside, f"sockets off the loopback: {outside}"


# ------------------------------------------------------------------ a TLS scheduler

@pytest.mark.timeout(60)
def test_an_ensemble_over_tls_is_the_serial_one(case, serial, pki, tls_cluster):
    config, members, _ = case
    security = ensemble.tls_security(pki["ca"], pki["client"], pki["client_key"])
    assert security.require_encryption
    ds = ensemble.run_ensemble(config, members, scheduler=tls_cluster.scheduler_address, security=security)
    xr.testing.assert_identical(_without_times(ds), _without_times(serial))


@pytest.mark.timeout(60)
def test_the_command_over_tls_with_the_run_file_table(case, serial, pki, tls_cluster, tmp_path, capsys):
    """[ensemble] names the scheduler and the client's files, relative to the run file; the netCDF written
    is the serial ensemble's."""
    _, _, directory = case
    certs = directory / "certs"
    certs.mkdir(exist_ok=True)
    for label in ("ca", "client", "client_key"):
        shutil.copy(pki[label], certs / f"{label}.pem")
    address = tls_cluster.scheduler_address
    toml = _run_file(directory, "tls.toml", table=(
        f'\n[ensemble]\nscheduler = "{address}"\ntls_ca_file = "certs/ca.pem"\ntls_cert = "certs/client.pem"\n'
        'tls_key = "certs/client_key.pem"\n'))
    assert main(["ensemble", str(toml), "--out", str(tmp_path / "tls.nc")]) == 0
    assert "8 members (0 failed) in" in capsys.readouterr().out
    ensemble.write_netcdf(serial, tmp_path / "serial.nc")
    with xr.open_dataset(tmp_path / "tls.nc") as over_tls, xr.open_dataset(tmp_path / "serial.nc") as alone:
        xr.testing.assert_identical(_without_times(over_tls.load()), _without_times(alone.load()))


@pytest.mark.timeout(60)
def test_a_client_without_tls_is_refused(case, tls_cluster, short_connect, capsys):
    """dask's own client on tcp:// to the TLS port, and the command given that address, are refused."""
    _, _, directory = case
    plain = tls_cluster.scheduler_address.replace("tls://", "tcp://")
    with pytest.raises(OSError):
        distributed.Client(plain, timeout=5)
    assert main(["ensemble", str(_run_file(directory, "plain.toml")), "--scheduler", plain]) == 1
    err = capsys.readouterr().err
    assert f"landlab-avalanche: error: scheduler: cannot connect to {plain} (" in err
    assert "if the scheduler uses TLS, give its tls:// address and the certificates" in err
    assert len(err.strip().splitlines()) == 1, err
    with distributed.Client(tls_cluster) as still:  # the scheduler and its worker are unharmed
        assert len(still.scheduler_info()["workers"]) == 1


@pytest.mark.timeout(60)
@pytest.mark.parametrize("whose", ["client certificate", "CA"])
def test_a_certificate_of_another_ca_is_refused(case, pki, stranger, tls_cluster, short_connect, whose):
    """A client certificate the scheduler's CA did not sign, or a CA that did not sign the scheduler's."""
    config, members, _ = case
    if whose == "CA":
        security = ensemble.tls_security(stranger["ca"], pki["client"], pki["client_key"])
    else:
        security = ensemble.tls_security(pki["ca"], stranger["client"], stranger["client_key"])
    address = tls_cluster.scheduler_address
    with pytest.raises(OSError, match=f"scheduler: cannot connect to {address} "):
        ensemble.run_ensemble(config, members[:1], scheduler=address, security=security)


# ------------------------------------------------------------------ refused before anything starts

@pytest.mark.parametrize("options, message", [
    (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", "{ca}", "--tls-cert", "{client}"],
     "--tls-key: missing; --tls-cert needs its private key (--tls-key)"),
    (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", "{ca}", "--tls-key", "{client_key}"],
     "--tls-cert: missing; --tls-key is the key of a certificate"),
    (["--scheduler", "tls://127.0.0.1:9", "--tls-cert", "{client}", "--tls-key", "{client_key}"],
     "--tls-ca-file: missing; a tls:// scheduler needs the certificate of the CA"),
    (["--scheduler", "tls://127.0.0.1:9"],
     "--scheduler: tls://127.0.0.1:9 is a TLS scheduler; give --tls-ca-file, --tls-cert and --tls-key too"),
    (["--scheduler", "tcp://127.0.0.1:9", "--tls-ca-file", "{ca}"],
     "--tls-ca-file: only with a tls:// scheduler (tls://host:port), got --scheduler tcp://127.0.0.1:9"),
    (["--tls-cert", "{client}", "--tls-key", "{client_key}"],
     "--tls-cert: only with a tls:// scheduler (tls://host:port), got --scheduler local (the local cluster listens "
     "on 127.0.0.1 only and uses no TLS)"),
    (["--scheduler", "serial", "--tls-key", "{client_key}"], "--tls-key: only with a tls:// scheduler"),
    (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", "{ca}", "--tls-cert", "{dir}/missing.pem",
      "--tls-key", "{client_key}"], "--tls-cert: no such file: {dir}/missing.pem"),
    (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", "{client_key}", "--tls-cert", "{client}",
      "--tls-key", "{client_key}"], "--tls-ca-file: {client_key} holds no PEM certificate"),
    (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", "{ca}", "--tls-cert", "{client}", "--tls-key", "{client}"],
     "--tls-key: {client} holds no PEM private key"),
    (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", "{ca}", "--tls-cert", "{client}",
      "--tls-key", "{cluster_key}"], "--tls-key: {cluster_key} is not the key of the certificate {client} (--tls-cert)"),
    (["--scheduler", "tls://127.0.0.1:9", "--tls-ca-file", "{ca}", "--tls-cert", "{cluster}",
      "--tls-key", "{client_key_encrypted}"], "--tls-key: {client_key_encrypted} is encrypted"),
    (["--scheduler", "serial", "--dashboard"], "--dashboard: only with the local cluster (scheduler local; "),
    (["--scheduler", "tcp://127.0.0.1:9", "--dashboard"], "--dashboard: only with the local cluster (scheduler "
     "local; a running scheduler serves its own dashboard, serial runs no dask), got --scheduler tcp://127.0.0.1:9"),
])
def test_bad_connection_options_are_refused_in_one_line(case, pki, tmp_path, capsys, options, message):
    _, _, directory = case
    names = {**pki, "dir": str(tmp_path)}
    toml = _run_file(directory)
    assert main(["ensemble", str(toml), *(o.format(**names) for o in options)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"landlab-avalanche: error: {message.format(**names)}"), err
    assert len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("table, options, message", [
    ('tls_crt = "c.pem"', [], "ensemble.tls_crt: unknown key; did you mean tls_cert?"),
    ("dashboard = 1", [], "ensemble.dashboard: must be true or false, got 1"),
    ("workers = 0", [], "ensemble.workers: must be an integer >= 1, got 0"),
    ("scheduler = 8786", [], "ensemble.scheduler: must be a non-empty string"),
    ('scheduler = "tls://127.0.0.1:9"\ntls_ca_file = "certs/ca.pem"\ntls_cert = "certs/client.pem"', [],
     "ensemble.tls_key: missing; ensemble.tls_cert needs its private key (ensemble.tls_key)"),
    ('scheduler = "tls://127.0.0.1:9"\ntls_ca_file = "nowhere/ca.pem"\ntls_cert = "certs/client.pem"\n'
     'tls_key = "certs/client_key.pem"', [], "ensemble.tls_ca_file: no such file: {dir}/nowhere/ca.pem"),
    # an option wins over the table: the scheduler given, the table's files are then refused with it
    ('scheduler = "tls://127.0.0.1:9"\ntls_ca_file = "certs/ca.pem"', ["--scheduler", "serial"],
     "ensemble.tls_ca_file: only with a tls:// scheduler (tls://host:port), got --scheduler serial"),
    ('scheduler = "serial"\ndashboard = true', [], "ensemble.dashboard: only with the local cluster (scheduler local; "
     "a running scheduler serves its own dashboard, serial runs no dask), got ensemble.scheduler serial"),
])
def test_bad_ensemble_tables_are_refused_naming_the_key(case, pki, tmp_path, capsys, table, options, message):
    _files(tmp_path)
    (tmp_path / "certs").mkdir()
    for label in ("ca", "client", "client_key"):
        shutil.copy(pki[label], tmp_path / "certs" / f"{label}.pem")
    toml = _run_file(tmp_path, table=f"\n[ensemble]\n{table}\n")
    assert main(["ensemble", str(toml), *options]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"landlab-avalanche: error: {message.format(dir=tmp_path)}"), err
    assert len(err.strip().splitlines()) == 1, err


def test_the_table_s_paths_start_from_the_run_file_and_options_win(tmp_path):
    _files(tmp_path)
    toml = _run_file(tmp_path, table='\n[ensemble]\nscheduler = "serial"\nworkers = 2\ntls_cert = "a/b.pem"\n')
    settings = ensemble.load_settings(toml)
    assert settings == {"scheduler": "serial", "workers": 2, "dashboard": None, "tls_ca_file": None,
                        "tls_cert": str(tmp_path / "a" / "b.pem"), "tls_key": None}
    assert ensemble.load_settings(_run_file(tmp_path, "plain.toml")) == dict.fromkeys(ensemble.SETTINGS)
    from landlab_avalanche.cli import _ensemble_where, build_parser

    args = build_parser().parse_args(["ensemble", str(toml), "--scheduler", "serial", "--workers", "3"])
    where = _ensemble_where(args, ensemble.check_settings({"scheduler": "local", "workers": 2}))
    assert where == {"scheduler": "serial", "n_workers": 3, "security": None, "dashboard": False}


def test_the_python_api_refuses_security_and_dashboards_where_they_do_not_apply(case, pki):
    config, members, _ = case
    security = ensemble.tls_security(pki["ca"], pki["client"], pki["client_key"])
    cases = [
        (dict(scheduler="tls://127.0.0.1:9"), "security: the tls:// scheduler tls://127.0.0.1:9 needs a "
                                              "distributed.Security"),
        (dict(scheduler="local", security=security), "security: only with a tls:// scheduler address, got "
                                                     "scheduler='local'"),
        (dict(scheduler="tcp://127.0.0.1:9", security=security), "security: only with a tls:// scheduler address"),
        (dict(scheduler="tls://127.0.0.1:9", security={"tls_ca_file": pki["ca"]}),
         "security: must be a distributed.Security"),
        (dict(scheduler="serial", dashboard=True), "dashboard: only with the local cluster"),
        (dict(scheduler="local", dashboard="yes"), "dashboard: must be True, False or a function"),
    ]
    for kwargs, message in cases:
        with pytest.raises(ValueError) as error:
            ensemble.run_ensemble(config, members[:1], **kwargs)
        assert str(error.value).startswith(message), (kwargs, str(error.value))


def test_a_dashboard_without_bokeh_is_refused(case, monkeypatch):
    config, members, _ = case
    monkeypatch.setitem(sys.modules, "distributed.dashboard.scheduler", None)
    with pytest.raises(ValueError, match=r"^dashboard: needs bokeh >= 3.1 \(pip install bokeh\)"):
        ensemble.run_ensemble(config, members[:1], scheduler="local", dashboard=True)
