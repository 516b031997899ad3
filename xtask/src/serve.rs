//! The viewer's static file server: `127.0.0.1` only, `GET`/`HEAD` only, files only (no
//! directory listings, no uploads), from a fixed set of mounts (`/` → `web/`, `/scenes/` →
//! `scenes/`, `/models/` → `models/`, ...). A request path is resolved by [`resolve`], which
//! rejects anything that could leave its mount: `..`, backslashes, NUL, percent-encoded
//! separators, and (after canonicalising) symlinks that point outside. A file with an
//! up-to-date `.gz` sibling (the wasm bundle) or copy in its mount's gzip folder (the models) is sent compressed to clients that accept gzip.

use anyhow::{Context, Result};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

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
}

impl Server {
    /// Binds `127.0.0.1:port` (`0` picks a free port).
    pub fn bind(port: u16, mounts: Vec<Mount>) -> Result<Server> {
        let listener = TcpListener::bind(SocketAddr::from((Ipv4Addr::LOCALHOST, port)))
            .with_context(|| format!("could not listen on 127.0.0.1:{port} (in use? pick another with --port)"))?;
        Ok(Server { listener, mounts: Arc::new(mounts), quiet: false })
    }

    pub fn url(&self) -> String {
        let port = self.listener.local_addr().map(|a| a.port()).unwrap_or(0);
        format!("http://127.0.0.1:{port}/")
    }

    pub fn serve_forever(self) {
        for stream in self.listener.incoming().flatten() {
            let mounts = self.mounts.clone();
            let quiet = self.quiet;
            std::thread::spawn(move || {
                let _ = handle(stream, &mounts, quiet);
            });
        }
    }

    /// Serves on a background thread (for the tests); the thread lives as long as the process.
    pub fn spawn(mut self) -> String {
        self.quiet = true;
        let url = self.url();
        std::thread::spawn(move || self.serve_forever());
        url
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

fn handle(mut stream: TcpStream, mounts: &[Mount], quiet: bool) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request_line = String::new();
    reader.by_ref().take(8192).read_line(&mut request_line)?;
    // Read the headers; only Accept-Encoding matters.
    let mut accepts_gzip = false;
    for _ in 0..200 {
        let mut line = String::new();
        if reader.by_ref().take(8192).read_line(&mut line)? == 0 || line == "\r\n" || line == "\n" {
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
}
