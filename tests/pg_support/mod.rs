//! A PostgreSQL database for a test: `ROADLUX_TEST_DATABASE_URL` when it is set (a fresh
//! database is created on that server), else a throwaway cluster (`initdb` + `pg_ctl` on a
//! free port in a temporary directory, stopped when dropped) when the server binaries are
//! installed, else `None` after printing why the test was skipped. With
//! `ROADLUX_REQUIRE_POSTGRES=1` (CI) a skip is a failure.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Stdio};

pub struct Pg {
    /// URL of the test's own database.
    pub url: String,
    cluster: Option<Cluster>,
}

struct Cluster {
    dir: PathBuf,
    bin: PathBuf,
    port: u16,
    as_postgres: bool,
}

fn run(c: &Cluster, tool: &str, args: &[&str]) -> bool {
    let exe = c.bin.join(tool);
    let mut cmd = if c.as_postgres {
        let mut k = Command::new("runuser");
        k.args(["-u", "postgres", "--"]).arg(&exe);
        k
    } else {
        Command::new(&exe)
    };
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

impl Cluster {
    fn start(&self) -> bool {
        let dir = self.dir.to_str().unwrap();
        let opts = format!(
            "-p {} -k {dir} -c listen_addresses=127.0.0.1 -c fsync=off",
            self.port
        );
        run(
            self,
            "pg_ctl",
            &[
                "-D",
                dir,
                "-o",
                &opts,
                "-w",
                "-l",
                &format!("{dir}/log"),
                "start",
            ],
        )
    }

    fn stop(&self) {
        run(
            self,
            "pg_ctl",
            &[
                "-D",
                self.dir.to_str().unwrap(),
                "-m",
                "immediate",
                "-w",
                "stop",
            ],
        );
    }
}

impl Drop for Cluster {
    // Also when a test panics half-way through its set-up: no cluster outlives its test.
    fn drop(&mut self) {
        self.stop();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

impl Pg {
    /// Stops the throwaway cluster (the database "goes away"); false with an external URL.
    pub fn stop(&self) -> bool {
        self.cluster.as_ref().map(|c| c.stop()).is_some()
    }

    /// Starts it again.
    pub fn start(&self) -> bool {
        self.cluster.as_ref().is_some_and(|c| c.start())
    }
}

fn skip(why: &str) -> Option<Pg> {
    if std::env::var("ROADLUX_REQUIRE_POSTGRES").is_ok_and(|v| v == "1") {
        panic!("ROADLUX_REQUIRE_POSTGRES=1 but the PostgreSQL tests cannot run: {why}");
    }
    eprintln!("SKIPPED (no PostgreSQL): {why}");
    None
}

fn server_bin() -> Option<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir("/usr/lib/postgresql")
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.path().join("bin"))
        .filter(|b| b.join("initdb").exists() && b.join("pg_ctl").exists())
        .collect();
    found.sort();
    found.pop()
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| o.stdout.starts_with(b"0\n"))
}

fn throwaway(bin: PathBuf, tag: &str) -> Option<Cluster> {
    let dir = std::env::temp_dir().join(format!(
        "roadlux-pg-{tag}-{}-{}",
        std::process::id(),
        uuid::Uuid::now_v7().simple()
    ));
    std::fs::create_dir_all(&dir).ok()?;
    let as_postgres = is_root();
    if as_postgres {
        // initdb refuses to run as root: the cluster belongs to the `postgres` user.
        let ok = Command::new("chown")
            .args(["postgres:postgres", dir.to_str()?])
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            return None;
        }
    }
    let c = Cluster {
        dir,
        bin,
        port: free_port(),
        as_postgres,
    };
    let d = c.dir.to_str()?;
    if !run(&c, "initdb", &["-D", d, "-A", "trust", "-U", "postgres"]) || !c.start() {
        return None; // dropping `c` stops and removes it
    }
    Some(c)
}

/// `url` with its database name replaced by `db`.
fn with_db(url: &str, db: &str) -> String {
    let (base, query) = url
        .split_once('?')
        .map_or((url, None), |(b, q)| (b, Some(q)));
    let scheme_end = base.find("://").map_or(0, |i| i + 3);
    let root = match base[scheme_end..].find('/') {
        Some(i) => &base[..scheme_end + i],
        None => base,
    };
    match query {
        Some(q) => format!("{root}/{db}?{q}"),
        None => format!("{root}/{db}"),
    }
}

fn create_db(admin: &str, tag: &str) -> Result<String, String> {
    let mut c = postgres::Client::connect(admin, postgres::NoTls).map_err(|e| e.to_string())?;
    let db = format!("roadlux_{tag}_{}", uuid::Uuid::now_v7().simple());
    c.batch_execute(&format!("CREATE DATABASE {db}"))
        .map_err(|e| e.to_string())?;
    Ok(with_db(admin, &db))
}

/// A fresh database for the test `tag`, or `None` (skipped, with the reason printed).
pub fn database(tag: &str) -> Option<Pg> {
    if let Ok(url) = std::env::var("ROADLUX_TEST_DATABASE_URL") {
        return match create_db(&url, tag) {
            Ok(url) => Some(Pg { url, cluster: None }),
            Err(e) => panic!("ROADLUX_TEST_DATABASE_URL is set but unusable: {e}"),
        };
    }
    let Some(bin) = server_bin() else {
        return skip(
            "ROADLUX_TEST_DATABASE_URL is not set and no PostgreSQL server binaries in \
             /usr/lib/postgresql/*/bin (apt-get install postgresql)",
        );
    };
    let Some(c) = throwaway(bin, tag) else {
        return skip("initdb/pg_ctl could not start a throwaway cluster");
    };
    let admin = format!("postgres://postgres@127.0.0.1:{}/postgres", c.port);
    match create_db(&admin, tag) {
        Ok(url) => Some(Pg {
            url,
            cluster: Some(c),
        }),
        Err(e) => {
            drop(c);
            skip(&format!("the throwaway cluster did not answer: {e}"))
        }
    }
}
