//! `tetvr serve`: the web page (`web/`, built by `web/build.sh`) and a directory of meshes over HTTP on
//! 127.0.0.1, for the browser. The page opens `/meshes/NAME` with `?url=/meshes/NAME`, and lists the
//! directory from `/meshes/`. Any static server does as well; this one needs nothing installed and
//! sends the headers that make the page cross-origin isolated.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};

#[derive(clap::Args)]
#[command(after_help = "Examples:\n  web/build.sh && tetvr serve ../shared/data     then open http://127.0.0.1:8080/?url=/meshes/post.vtk\n  \
                        tetvr serve . --port 9000 --page site/         a page built elsewhere")]
pub struct Args {
    /// The directory whose files the page may open (`/meshes/NAME`); its files only, not its subdirectories' parents.
    #[arg(value_name = "DIR", default_value = ".")]
    dir: PathBuf,
    /// The port on 127.0.0.1 (0 picks a free one; the address is printed).
    #[arg(long, default_value_t = 8080)]
    port: u16,
    /// The built page [default: web/dist of the checkout this tetvr was built from].
    #[arg(long, value_name = "DIR")]
    page: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let page = args.page.clone().unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("web/dist"));
    if !page.join("index.html").is_file() {
        anyhow::bail!(
            "{} holds no built page (index.html): build it with web/build.sh (it needs `rustup target add wasm32-unknown-unknown` and wasm-bindgen-cli), or name one with --page DIR",
            page.display()
        );
    }
    if !args.dir.is_dir() {
        anyhow::bail!("{}: not a directory of meshes", args.dir.display());
    }
    let listener = TcpListener::bind(("127.0.0.1", args.port)).map_err(|e| anyhow::anyhow!("cannot listen on 127.0.0.1:{}: {e} (another server on it? try --port 0)", args.port))?;
    let address = listener.local_addr()?;
    println!("serving the page {} and the meshes in {} on http://{address}/ (Ctrl-C stops)", page.display(), args.dir.display());
    let roots = Roots { page, meshes: args.dir };
    for stream in listener.incoming().flatten() {
        let roots = roots.clone();
        std::thread::spawn(move || {
            // A client that goes away mid-answer is its own business.
            let _ = answer(stream, &roots);
        });
    }
    Ok(())
}

#[derive(Clone)]
struct Roots {
    page: PathBuf,
    meshes: PathBuf,
}

/// What a request asks for.
enum Target {
    File(PathBuf),
    Listing,
    Missing,
}

impl Roots {
    fn target(&self, url_path: &str) -> Target {
        let path = url_path.split(['?', '#']).next().unwrap_or("");
        let decoded = percent_decode(path);
        let (root, rest) = match decoded.strip_prefix("/meshes/") {
            Some("") => return Target::Listing,
            Some(rest) => (&self.meshes, rest.to_string()),
            None => (&self.page, decoded.trim_start_matches('/').to_string()),
        };
        let rest = if rest.is_empty() { "index.html".to_string() } else { rest };
        // Only plain names inside the root: no `..`, no absolute paths.
        let relative = Path::new(&rest);
        if !relative.components().all(|c| matches!(c, Component::Normal(_))) {
            return Target::Missing;
        }
        let file = root.join(relative);
        if file.is_file() { Target::File(file) } else { Target::Missing }
    }

    /// The mesh directory's files, as JSON: `[{"name": ..., "bytes": ...}]`, by name.
    fn listing(&self) -> Vec<u8> {
        let mut files: Vec<(String, u64)> = std::fs::read_dir(&self.meshes)
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let meta = e.metadata().ok().filter(|m| m.is_file())?;
                Some((e.file_name().to_str()?.to_string(), meta.len()))
            })
            .collect();
        files.sort();
        let entries: Vec<serde_json::Value> = files.into_iter().map(|(name, bytes)| serde_json::json!({"name": name, "bytes": bytes})).collect();
        serde_json::to_vec(&entries).expect("a listing serialises")
    }
}

fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = (bytes[i] == b'%').then(|| s.get(i + 1..i + 3)).flatten().and_then(|h| u8::from_str_radix(h, 16).ok());
        match hex {
            Some(b) => {
                out.push(b);
                i += 3;
            }
            None => {
                out.push(bytes[i]);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" => "text/javascript",
        "wasm" => "application/wasm",
        "json" => "application/json",
        "css" => "text/css",
        "png" => "image/png",
        "svg" => "image/svg+xml",
        _ => "application/octet-stream",
    }
}

fn answer(stream: TcpStream, roots: &Roots) -> std::io::Result<()> {
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut line = String::new();
    reader.read_line(&mut line)?;
    // The headers are read and dropped: nothing here depends on them.
    let mut header = String::new();
    while reader.read_line(&mut header)? > 2 {
        header.clear();
    }
    let mut words = line.split_whitespace();
    let (method, path) = (words.next().unwrap_or(""), words.next().unwrap_or("/"));
    let (mut out, head) = (stream, method == "HEAD");
    if method != "GET" && !head {
        return respond(&mut out, "405 Method Not Allowed", "text/plain", b"tetvr serve answers GET and HEAD\n", false);
    }
    match roots.target(path) {
        Target::Listing => respond(&mut out, "200 OK", "application/json", &roots.listing(), head),
        Target::File(file) => {
            let mut body = Vec::new();
            std::fs::File::open(&file)?.read_to_end(&mut body)?;
            respond(&mut out, "200 OK", content_type(&file), &body, head)
        }
        Target::Missing => respond(&mut out, "404 Not Found", "text/plain", format!("no {path} here\n").as_bytes(), head),
    }
}

/// One answer, then the connection closes. The isolation headers let the page use threads
/// (SharedArrayBuffer) where the browser allows them.
fn respond(out: &mut TcpStream, status: &str, content_type: &str, body: &[u8], head: bool) -> std::io::Result<()> {
    let header = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\nCross-Origin-Opener-Policy: same-origin\r\nCross-Origin-Embedder-Policy: require-corp\r\nConnection: close\r\n\r\n",
        body.len()
    );
    out.write_all(header.as_bytes())?;
    if !head {
        out.write_all(body)?;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roots() -> (tempfile::TempDir, Roots) {
        let dir = tempfile::tempdir().unwrap();
        let (page, meshes) = (dir.path().join("page"), dir.path().join("meshes"));
        std::fs::create_dir_all(&page).unwrap();
        std::fs::create_dir_all(&meshes).unwrap();
        std::fs::write(page.join("index.html"), "<!doctype html>").unwrap();
        std::fs::write(page.join("tetvr_web_bg.wasm"), b"\0asm").unwrap();
        std::fs::write(meshes.join("a b.vtk"), "x").unwrap();
        std::fs::write(dir.path().join("secret"), "no").unwrap();
        (dir, Roots { page, meshes })
    }

    fn file(t: Target) -> Option<String> {
        match t {
            Target::File(p) => Some(p.file_name().unwrap().to_str().unwrap().to_string()),
            _ => None,
        }
    }

    #[test]
    fn the_page_and_the_meshes_are_served_and_nothing_outside_them() {
        let (_dir, roots) = roots();
        assert_eq!(file(roots.target("/")).as_deref(), Some("index.html"));
        assert_eq!(file(roots.target("/?url=/meshes/x.vtu")).as_deref(), Some("index.html"));
        assert_eq!(file(roots.target("/tetvr_web_bg.wasm")).as_deref(), Some("tetvr_web_bg.wasm"));
        assert_eq!(file(roots.target("/meshes/a%20b.vtk")).as_deref(), Some("a b.vtk"));
        assert!(matches!(roots.target("/meshes/"), Target::Listing));
        for outside in ["/../secret", "/meshes/../secret", "/meshes/%2e%2e/secret", "/meshes//etc/passwd", "/nothing.js"] {
            assert!(matches!(roots.target(outside), Target::Missing), "{outside}");
        }
        let listing: serde_json::Value = serde_json::from_slice(&roots.listing()).unwrap();
        assert_eq!(listing, serde_json::json!([{"name": "a b.vtk", "bytes": 1}]));
        assert_eq!(content_type(Path::new("x.wasm")), "application/wasm");
    }
}
