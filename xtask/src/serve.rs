//! The viewer's static file server: `127.0.0.1` only, `GET`/`HEAD` only, files only (no
//! directory listings, no uploads), from a fixed set of mounts (`/` → `web/`, `/scenes/` →
//! `scenes/`, `/models/` → `models/`, ...). A request path is resolved by [`resolve`], which
//! rejects anything that could leave its mount: `..`, backslashes, NUL, percent-encoded
//! separators, and (after canonicalising) symlinks that point outside. A file with an
//! up-to-date `.gz` sibling (the wasm bundle) or copy in its mount's gzip folder (the models) is sent compressed to clients that accept gzip.
//!
//! Resources are bounded ([`Limits`]): each client address gets at most `per_client`
//! connections at a time and the server `total`, each with one deadline for reading its
//! request; a connection over a limit gets `503` with `Retry-After` at once and is closed, so
//! a client that opens connections and never sends cannot exhaust threads.

use anyhow::{Context, Result};
use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How much of the machine the server may use.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Connections one client address may have open at a time (a browser opens about 6).
    pub per_client: u32,
    /// Connections the server handles at a time, all clients together (one thread each).
    pub total: u32,
    /// Time a client has to send its whole request line and headers.
    pub request_deadline: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { per_client: 64, total: 512, request_deadline: Duration::from_secs(10) }
    }
}

/// The connections being handled, per client address; a [`Slot`] gives its place back on drop.
#[derive(Debug, Default)]
struct Slots {
    open: Mutex<(HashMap<IpAddr, u32>, u32)>,
    /// The most connections one client ever had at a time (for the tests).
    peak_per_client: std::sync::atomic::AtomicU32,
}

struct Slot {
    slots: Arc<Slots>,
    client: IpAddr,
}

impl Slots {
    fn acquire(self: &Arc<Self>, client: IpAddr, limits: &Limits) -> Option<Slot> {
        let mut guard = self.open.lock().unwrap_or_else(|e| e.into_inner());
        let (per_client, total) = &mut *guard;
        let mine = per_client.entry(client).or_insert(0);
        if *mine >= limits.per_client || *total >= limits.total {
            return None;
        }
        *mine += 1;
        *total += 1;
        self.peak_per_client.fetch_max(*mine, std::sync::atomic::Ordering::Relaxed);
        Some(Slot { slots: self.clone(), client })
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        let mut guard = self.slots.open.lock().unwrap_or_else(|e| e.into_inner());
        let (per_client, total) = &mut *guard;
        if let Some(n) = per_client.get_mut(&self.client) {
            *n -= 1;
            if *n == 0 {
                per_client.remove(&self.client);
            }
        }
        *total = total.saturating_sub(1);
    }
}

/// A URL prefix served from a directory. `prefix` is `""` for the root or e.g. `"scenes"`.
#[derive(Clone, Debug)]
pub struct Mount {
    pub prefix: String,
    pub dir: PathBuf,
    /// A folder of gzip copies (`<relative path>.gz`) of files under `dir`, for a committed
    /// folder that should not get `.gz` siblings (the models).
    pub gzip_copies: Option<PathBuf>,
}

impl Mount {
    pub fn new(prefix: &str, dir: impl Into<PathBuf>) -> Mount {
        Mount { prefix: prefix.trim_matches('/').to_string(), dir: dir.into(), gzip_copies: None }
    }

    pub fn with_gzip_copies(mut self, dir: impl Into<PathBuf>) -> Mount {
        self.gzip_copies = Some(dir.into());
        self
    }
}

/// Why a request path was refused.
#[derive(Debug, PartialEq, Eq)]
pub enum Refusal {
    /// 400: the path is malformed or tries to leave its mount.
    BadPath,
    /// 404: no such file under any mount.
    NotFound,
}

fn percent_decode(s: &str) -> Option<Vec<u8>> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(out)
}

/// The decoded, checked segments of a URL path (query and fragment dropped).
pub fn segments(url_path: &str) -> Result<Vec<String>, Refusal> {
    let path = url_path.split(['?', '#']).next().unwrap_or("");
    if !path.starts_with('/') {
        return Err(Refusal::BadPath);
    }
    let mut out = Vec::new();
    for raw in path.split('/').filter(|s| !s.is_empty()) {
        let decoded = percent_decode(raw).ok_or(Refusal::BadPath)?;
        let seg = String::from_utf8(decoded).map_err(|_| Refusal::BadPath)?;
        let bad = seg == "."
            || seg == ".."
            || seg.contains(['/', '\\', '\0', ':'])
            || seg.starts_with('.') && seg != ".well-known";
        if bad {
            return Err(Refusal::BadPath);
        }
        out.push(seg);
    }
    Ok(out)
}

/// The file a URL path names, or why not. Directories give their `index.html` when they have
/// one; dot-files are never served.
pub fn resolve(mounts: &[Mount], url_path: &str) -> Result<PathBuf, Refusal> {
    let segs = segments(url_path)?;
    // The longest matching prefix wins, so `/scenes/x` goes to the scenes mount, not web/scenes.
    let mut best: Option<(&Mount, usize)> = None;
    for m in mounts {
        let prefix: Vec<&str> = m.prefix.split('/').filter(|s| !s.is_empty()).collect();
        if segs.len() >= prefix.len()
            && segs.iter().zip(&prefix).all(|(a, b)| a == b)
            && best.is_none_or(|(_, n)| prefix.len() > n)
        {
            best = Some((m, prefix.len()));
        }
    }
    let (mount, skip) = best.ok_or(Refusal::NotFound)?;
    let root = mount.dir.canonicalize().map_err(|_| Refusal::NotFound)?;
    let mut path = root.clone();
    for s in &segs[skip..] {
        path.push(s);
    }
    let mut path = path.canonicalize().map_err(|_| Refusal::NotFound)?;
    if !path.starts_with(&root) {
        return Err(Refusal::BadPath);
    }
    if path.is_dir() {
        path.push("index.html");
    }
    if path.is_file() {
        Ok(path)
    } else {
        Err(Refusal::NotFound)
    }
}

pub fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "json" => "application/json",
        "wasm" => "application/wasm",
        "png" => "image/png",
        "svg" => "image/svg+xml",
        "onnx" => "application/octet-stream",
        "gz" => "application/gzip",
        "wav" => "audio/wav",
        "ogg" => "audio/ogg",
        "flac" => "audio/flac",
        "md" | "txt" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

/// A bound server; [`Server::serve_forever`] or [`Server::spawn`] answers requests.
pub struct Server {
    listener: TcpListener,
    mounts: Arc<Vec<Mount>>,
    pub quiet: bool,
    pub limits: Limits,
    slots: Arc<Slots>,
}

impl Server {
    /// Binds `127.0.0.1:port` (`0` picks a free port).
    pub fn bind(port: u16, mounts: Vec<Mount>) -> Result<Server> {
        let listener = TcpListener::bind(SocketAddr::from((Ipv4Addr::LOCALHOST, port)))
            .with_context(|| format!("could not listen on 127.0.0.1:{port} (in use? pick another with --port)"))?;
        Ok(Server {
            listener,
            mounts: Arc::new(mounts),
            quiet: false,
            limits: Limits::default(),
            slots: Arc::default(),
        })
    }

    pub fn url(&self) -> String {
        let port = self.listener.local_addr().map(|a| a.port()).unwrap_or(0);
        format!("http://127.0.0.1:{port}/")
    }

    pub fn serve_forever(self) {
        // Connections over a limit are answered 503 by one thread, one at a time, so refusing
        // costs no thread per connection; when even its queue is full they are dropped.
        let (busy_tx, busy_rx) = std::sync::mpsc::sync_channel::<TcpStream>(256);
        std::thread::spawn(move || {
            for mut stream in busy_rx {
                let _ = respond_busy(&mut stream);
            }
        });
        for stream in self.listener.incoming().flatten() {
            let Ok(peer) = stream.peer_addr() else { continue };
            let Some(slot) = self.slots.acquire(peer.ip(), &self.limits) else {
                let _ = busy_tx.try_send(stream);
                continue;
            };
            let mounts = self.mounts.clone();
            let (quiet, deadline) = (self.quiet, self.limits.request_deadline);
            let spawned = std::thread::Builder::new().spawn(move || {
                let _slot = slot;
                let _ = handle(stream, &mounts, quiet, deadline);
            });
            if spawned.is_err() && !self.quiet {
                eprintln!("could not start a thread for a connection from {peer}; dropped it");
            }
        }
    }

    /// Serves on a background thread (for the tests); the thread lives as long as the process.
    pub fn spawn(self) -> String {
        self.spawn_watched().0
    }

    /// [`Server::spawn`], plus a handle on the most connections one client had at a time.
    fn spawn_watched(mut self) -> (String, Arc<Slots>) {
        self.quiet = true;
        let url = self.url();
        let slots = self.slots.clone();
        std::thread::spawn(move || self.serve_forever());
        (url, slots)
    }
}

/// Whether `packed` exists and is at least as new as `plain`.
pub fn is_fresh(plain: &Path, packed: &Path) -> bool {
    let times =
        || Some((std::fs::metadata(plain).ok()?.modified().ok()?, std::fs::metadata(packed).ok()?.modified().ok()?));
    times().is_some_and(|(p, g)| g >= p)
}

/// The precompressed copy of `path` (a resolved file): its sibling `file.gz`, else the copy in
/// its mount's [`Mount::gzip_copies`] folder; only when at least as new as `path`.
pub fn gzip_copy(mounts: &[Mount], path: &Path) -> Option<PathBuf> {
    let mut name = path.file_name()?.to_os_string();
    name.push(".gz");
    let sibling = path.with_file_name(&name);
    if is_fresh(path, &sibling) {
        return Some(sibling);
    }
    mounts.iter().find_map(|m| {
        let rel = path.strip_prefix(m.dir.canonicalize().ok()?).ok()?;
        let mut copy = m.gzip_copies.as_ref()?.join(rel).into_os_string();
        copy.push(".gz");
        let copy = PathBuf::from(copy);
        is_fresh(path, &copy).then_some(copy)
    })
}

fn respond(stream: &mut TcpStream, status: &str, kind: &str, body: &[u8], head_only: bool) -> std::io::Result<()> {
    respond_encoded(stream, status, kind, None, body, head_only)
}

fn respond_encoded(
    stream: &mut TcpStream,
    status: &str,
    kind: &str,
    encoding: Option<&str>,
    body: &[u8],
    head_only: bool,
) -> std::io::Result<()> {
    let encoding = encoding.map(|e| format!("Content-Encoding: {e}\r\nVary: Accept-Encoding\r\n")).unwrap_or_default();
    let header = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\n{encoding}Content-Length: {}\r\nCache-Control: no-cache\r\n\
         X-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(header.as_bytes())?;
    if !head_only {
        stream.write_all(body)?;
    }
    stream.flush()
}

/// `503` with `Retry-After`, then a graceful close: the request the client may already have
/// sent is read and dropped first (briefly), since closing a socket with unread data resets
/// the connection and the client would lose the answer.
fn respond_busy(stream: &mut TcpStream) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_millis(50)))?;
    stream.set_write_timeout(Some(Duration::from_millis(500)))?;
    let mut request = [0u8; 8192];
    let _ = stream.read(&mut request);
    let body = b"too many connections; retry\n";
    let header = format!(
        "HTTP/1.1 503 Service Unavailable\r\nContent-Type: text/plain\r\nContent-Length: {}\r\nRetry-After: 1\r\n\
         Connection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(header.as_bytes())?;
    stream.write_all(body)?;
    stream.flush()?;
    stream.shutdown(std::net::Shutdown::Write)?;
    let _ = stream.read(&mut request);
    Ok(())
}

fn handle(mut stream: TcpStream, mounts: &[Mount], quiet: bool, deadline: Duration) -> std::io::Result<()> {
    // One deadline for the whole request, not per read: a client that trickles a byte at a
    // time cannot hold its connection (and thread) for longer.
    let started = Instant::now();
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut read_line = |line: &mut String| -> std::io::Result<usize> {
        let left = deadline.checked_sub(started.elapsed()).filter(|d| !d.is_zero());
        let Some(left) = left else { return Err(std::io::ErrorKind::TimedOut.into()) };
        reader.get_ref().set_read_timeout(Some(left))?;
        reader.by_ref().take(8192).read_line(line)
    };
    let mut request_line = String::new();
    read_line(&mut request_line)?;
    // Read the headers; only Accept-Encoding matters.
    let mut accepts_gzip = false;
    for _ in 0..200 {
        let mut line = String::new();
        if read_line(&mut line)? == 0 || line == "\r\n" || line == "\n" {
            break;
        }
        if let Some((name, value)) = line.split_once(':') {
            if name.trim().eq_ignore_ascii_case("accept-encoding") && value.to_ascii_lowercase().contains("gzip") {
                accepts_gzip = true;
            }
        }
    }
    let mut parts = request_line.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    let head_only = method == "HEAD";
    if method != "GET" && !head_only {
        return respond(&mut stream, "405 Method Not Allowed", "text/plain", b"only GET and HEAD\n", false);
    }
    let result = resolve(mounts, target);
    if !quiet {
        let status = match &result {
            Ok(_) => "200",
            Err(Refusal::BadPath) => "400",
            Err(Refusal::NotFound) => "404",
        };
        eprintln!("{status} {method} {target}");
    }
    match result {
        Ok(path) => {
            if let Some(gz) = gzip_copy(mounts, &path).filter(|_| accepts_gzip) {
                if let Ok(body) = std::fs::read(&gz) {
                    return respond_encoded(&mut stream, "200 OK", content_type(&path), Some("gzip"), &body, head_only);
                }
            }
            match std::fs::read(&path) {
                Ok(body) => respond(&mut stream, "200 OK", content_type(&path), &body, head_only),
                Err(_) => respond(&mut stream, "404 Not Found", "text/plain", b"not found\n", head_only),
            }
        }
        Err(Refusal::BadPath) => respond(&mut stream, "400 Bad Request", "text/plain", b"bad path\n", head_only),
        Err(Refusal::NotFound) => respond(&mut stream, "404 Not Found", "text/plain", b"not found\n", head_only),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh tree per test (tests run in parallel): web/, scenes/ and a file outside both.
    fn fixture(test: &str) -> (PathBuf, Vec<Mount>) {
        let base = std::env::temp_dir().join(format!("xtask-serve-{test}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        for d in ["web/sub", "scenes", "outside"] {
            std::fs::create_dir_all(base.join(d)).unwrap();
        }
        std::fs::write(base.join("web/index.html"), "<h1>hi</h1>").unwrap();
        std::fs::write(base.join("web/sub/a b.js"), "x").unwrap();
        std::fs::write(base.join("web/.secret"), "no").unwrap();
        std::fs::write(base.join("scenes/s.json"), "{}").unwrap();
        std::fs::write(base.join("outside/passwd"), "root").unwrap();
        #[cfg(unix)]
        std::os::unix::fs::symlink(base.join("outside"), base.join("web/escape")).unwrap();
        let mounts = vec![Mount::new("", base.join("web")), Mount::new("scenes", base.join("scenes"))];
        (base, mounts)
    }

    #[test]
    fn serves_files_under_their_mounts() {
        let (base, m) = fixture("files");
        let web = base.join("web").canonicalize().unwrap();
        assert_eq!(resolve(&m, "/"), Ok(web.join("index.html")));
        assert_eq!(resolve(&m, "/index.html?v=1#x"), Ok(web.join("index.html")));
        assert_eq!(resolve(&m, "/sub/a%20b.js"), Ok(web.join("sub/a b.js")));
        assert_eq!(resolve(&m, "/scenes/s.json"), Ok(base.join("scenes/s.json").canonicalize().unwrap()));
        assert_eq!(resolve(&m, "/nope.js"), Err(Refusal::NotFound));
        assert_eq!(resolve(&m, "/sub"), Err(Refusal::NotFound), "no directory listing");
    }

    #[test]
    fn path_traversal_is_rejected() {
        let (_base, m) = fixture("traversal");
        for bad in [
            "/../outside/passwd",
            "/scenes/../../outside/passwd",
            "/%2e%2e/outside/passwd",
            "/%2E%2E%2Foutside%2Fpasswd",
            "/sub/..%5c..%5coutside%5cpasswd",
            "/sub/%00",
            "/.secret",
            "/scenes/./s.json",
            "/C:/x",
            "relative/path",
            "/%zz",
        ] {
            assert_eq!(resolve(&m, bad), Err(Refusal::BadPath), "{bad}");
        }
        // A symlink inside the mount that points outside it is refused after canonicalising.
        #[cfg(unix)]
        assert_eq!(resolve(&m, "/escape/passwd"), Err(Refusal::BadPath));
    }

    #[test]
    fn serves_over_http_on_loopback_only() {
        let (base, m) = fixture("http");
        let server = Server::bind(0, m).unwrap();
        assert!(server.url().starts_with("http://127.0.0.1:"));
        let url = server.spawn();
        let addr = url.trim_start_matches("http://").trim_end_matches('/').to_string();
        let get = |req: &str| {
            let mut s = TcpStream::connect(&addr).unwrap();
            s.write_all(req.as_bytes()).unwrap();
            let mut out = String::new();
            s.read_to_string(&mut out).unwrap();
            out
        };
        let ok = get("GET /scenes/s.json HTTP/1.1\r\nHost: x\r\n\r\n");
        assert!(ok.starts_with("HTTP/1.1 200") && ok.contains("application/json") && ok.ends_with("{}"), "{ok}");
        assert!(get("GET /../outside/passwd HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 400"));
        assert!(get("POST /index.html HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 405"));
        // A fresh .gz sibling goes to clients that accept gzip, with the original type.
        std::fs::write(base.join("web/b.wasm"), "plain").unwrap();
        std::fs::write(base.join("web/b.wasm.gz"), "packed").unwrap();
        let packed = get("GET /b.wasm HTTP/1.1\r\nAccept-Encoding: gzip, br\r\n\r\n");
        assert!(packed.contains("Content-Encoding: gzip") && packed.contains("application/wasm"), "{packed}");
        assert!(packed.ends_with("packed"));
        assert!(get("GET /b.wasm HTTP/1.1\r\n\r\n").ends_with("plain"));
        // A copy in the mount's gzip folder counts as well (the committed models get no siblings).
        std::fs::write(base.join("scenes/big.onnx"), "weights").unwrap();
        std::fs::create_dir_all(base.join("gz")).unwrap();
        std::fs::write(base.join("gz/big.onnx.gz"), "packed weights").unwrap();
        let m2 = vec![Mount::new("scenes", base.join("scenes")).with_gzip_copies(base.join("gz"))];
        let resolved = resolve(&m2, "/scenes/big.onnx").unwrap();
        assert_eq!(gzip_copy(&m2, &resolved), Some(base.join("gz/big.onnx.gz")));
        let plain = vec![Mount::new("scenes", base.join("scenes"))];
        assert_eq!(gzip_copy(&plain, &resolved), None, "no copy folder, no sibling");
        let _ = std::fs::remove_dir_all(base);
    }

    /// A GET with retries on 503 (what a browser does with Retry-After): the response text
    /// and how many 503s it took.
    fn get_with_retries(addr: &str, req: &str) -> (String, u32) {
        let mut busy = 0;
        loop {
            let mut s = TcpStream::connect(addr).unwrap();
            s.write_all(req.as_bytes()).unwrap();
            let mut out = String::new();
            let _ = s.read_to_string(&mut out);
            if out.starts_with("HTTP/1.1 503") || out.is_empty() {
                busy += 1;
                std::thread::sleep(Duration::from_millis(2));
                continue;
            }
            return (out, busy);
        }
    }

    #[test]
    fn a_client_over_its_connection_limit_gets_503_until_one_closes() {
        let (_base, m) = fixture("limit");
        let mut server = Server::bind(0, m).unwrap();
        server.limits = Limits { per_client: 4, total: 100, request_deadline: Duration::from_secs(30) };
        let (url, slots) = server.spawn_watched();
        let addr = url.trim_start_matches("http://").trim_end_matches('/').to_string();
        // Four connections that never send hold the client's four places.
        let idle: Vec<TcpStream> = (0..4).map(|_| TcpStream::connect(&addr).unwrap()).collect();
        let wait_for = |n: u32| {
            let t = Instant::now();
            while slots.open.lock().unwrap().1 != n {
                assert!(t.elapsed() < Duration::from_secs(10), "the server never reached {n} open connections");
                std::thread::sleep(Duration::from_millis(5));
            }
        };
        wait_for(4);
        let mut fifth = TcpStream::connect(&addr).unwrap();
        fifth.write_all(b"GET /scenes/s.json HTTP/1.1\r\n\r\n").unwrap();
        let mut out = String::new();
        fifth.read_to_string(&mut out).unwrap();
        assert!(out.starts_with("HTTP/1.1 503") && out.contains("Retry-After: 1"), "{out}");
        drop(idle);
        wait_for(0);
        let (ok, _) = get_with_retries(&addr, "GET /scenes/s.json HTTP/1.1\r\n\r\n");
        assert!(ok.starts_with("HTTP/1.1 200") && ok.ends_with("{}"), "{ok}");
    }

    #[test]
    fn a_request_must_arrive_within_its_deadline() {
        let (_base, m) = fixture("deadline");
        let mut server = Server::bind(0, m).unwrap();
        server.limits = Limits { per_client: 4, total: 100, request_deadline: Duration::from_millis(100) };
        let url = server.spawn();
        let addr = url.trim_start_matches("http://").trim_end_matches('/').to_string();
        let mut slow = TcpStream::connect(&addr).unwrap();
        // Trickle the request line, a byte every 20 ms: each read is quick, the whole is not.
        let t = Instant::now();
        let mut closed = false;
        for b in b"GET /scenes/s.json HTTP/1.1\r\n" {
            if slow.write_all(&[*b]).is_err() {
                closed = true;
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let mut out = String::new();
        let _ = slow.read_to_string(&mut out);
        assert!(closed || out.is_empty(), "a trickled request was served: {out}");
        assert!(t.elapsed() < Duration::from_secs(10));
    }

    #[test]
    fn serves_a_thousand_concurrent_requests_within_the_limits() {
        let (_base, m) = fixture("soak");
        let server = Server::bind(0, m).unwrap();
        let per_client = server.limits.per_client;
        let (url, slots) = server.spawn_watched();
        let addr = Arc::new(url.trim_start_matches("http://").trim_end_matches('/').to_string());
        let start = Arc::new(std::sync::Barrier::new(1000));
        let clients: Vec<_> = (0..1000)
            .map(|_| {
                let (addr, start) = (addr.clone(), start.clone());
                std::thread::spawn(move || {
                    start.wait();
                    get_with_retries(&addr, "GET /index.html HTTP/1.1\r\n\r\n")
                })
            })
            .collect();
        let mut busy = 0;
        for c in clients {
            let (out, b) = c.join().unwrap();
            assert!(out.starts_with("HTTP/1.1 200") && out.ends_with("<h1>hi</h1>"), "{out}");
            busy += b;
        }
        let peak = slots.peak_per_client.load(std::sync::atomic::Ordering::Relaxed);
        assert!(peak <= per_client, "one client had {peak} connections at a time (limit {per_client})");
        eprintln!("1000 requests served; peak {peak} connections at a time; {busy} answered 503 first");
    }
}
