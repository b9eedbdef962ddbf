//! An animation's frames written as they come: MP4 (H.264 through `ffmpeg`, when it is installed),
//! animated PNG (pure Rust, always available) or a numbered PNG sequence. Encoding runs on its own
//! thread beside rendering, two frames queued at most: frames are streamed, never all held. A frame
//! is queued as the work that makes its pixels (the legend, the 8-bit conversion), so that work runs
//! on the encoder's thread too, not between renders.

use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::thread::JoinHandle;

/// What a movie's path asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum MovieFormat {
    /// `.mp4`: H.264 (yuv420p, as players expect) through ffmpeg.
    Mp4,
    /// `.png` or `.apng`: an animated PNG that loops.
    Apng,
    /// A path with a frame-number pattern (`frames/%04d.png`): one PNG per frame.
    PngSequence,
}

/// The formats by path, for messages.
pub const MOVIE_FORMATS: &str = ".mp4 (H.264 through ffmpeg), .png or .apng (animated PNG), or a numbered sequence such as frames/%04d.png";

impl MovieFormat {
    pub fn of(path: &Path) -> Result<MovieFormat> {
        let name = path.to_string_lossy();
        let extension = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        match extension.as_str() {
            "png" if frame_pattern(&name).is_some() => Ok(MovieFormat::PngSequence),
            "png" | "apng" => Ok(MovieFormat::Apng),
            "mp4" => Ok(MovieFormat::Mp4),
            _ => Err(Error::Usage(format!("{}: an animation is written as {MOVIE_FORMATS}", path.display()))),
        }
    }
}

/// Where `%d` or `%0Nd` is in `name`: (start, end, width).
fn frame_pattern(name: &str) -> Option<(usize, usize, usize)> {
    let start = name.rfind('%')?;
    let rest = &name[start + 1..];
    let digits = rest.chars().take_while(char::is_ascii_digit).count();
    rest[digits..].starts_with('d').then(|| (start, start + 1 + digits + 1, rest[..digits].parse().unwrap_or(0)))
}

/// The path of frame `index` of a sequence `pattern`.
pub fn sequence_path(pattern: &Path, index: u32) -> PathBuf {
    let name = pattern.to_string_lossy();
    match frame_pattern(&name) {
        Some((start, end, width)) => PathBuf::from(format!("{}{index:0width$}{}", &name[..start], &name[end..])),
        None => pattern.to_path_buf(),
    }
}

/// The work that makes one frame's 8-bit RGB rows, top first.
type FramePixels = Box<dyn FnOnce() -> Vec<u8> + Send>;

/// A movie being written: frames go to the encoder's thread in order.
pub struct Movie {
    frames: Option<SyncSender<FramePixels>>,
    encoder: Option<JoinHandle<Result<()>>>,
}

/// What writes the frames, on the encoder's thread.
enum Encoder {
    Ffmpeg { child: Child, input: ChildStdin, path: PathBuf },
    Apng(png::Writer<std::io::BufWriter<std::fs::File>>),
    Sequence { pattern: PathBuf, next: u32, width: u32, height: u32 },
}

impl Movie {
    /// Start writing `frames` frames of `width` x `height` at `fps` to `path` (format by its name). The
    /// file is created (or ffmpeg started) here, so a missing encoder or an unwritable path is told
    /// before anything renders.
    pub fn create(path: &Path, width: u32, height: u32, frames: u32, fps: f64) -> Result<Movie> {
        if !(fps > 0.0 && fps <= 240.0) {
            return Err(Error::Usage(format!("{fps} frames per second: give 1 to 240")));
        }
        let encoder = match MovieFormat::of(path)? {
            MovieFormat::Mp4 => ffmpeg(path, width, height, fps)?,
            MovieFormat::Apng => apng(path, width, height, frames, fps)?,
            MovieFormat::PngSequence => {
                let first = sequence_path(path, 0);
                if let Some(dir) = first.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir).map_err(|e| Error::Usage(format!("{}: cannot create the frames' folder: {e}", dir.display())))?;
                }
                Encoder::Sequence { pattern: path.to_path_buf(), next: 0, width, height }
            }
        };
        let (send, receive) = sync_channel::<FramePixels>(2);
        let expected = width as usize * height as usize * 3;
        let handle = std::thread::spawn(move || {
            let mut encoder = encoder;
            for pixels in receive {
                let rgb = pixels();
                if rgb.len() != expected {
                    return Err(Error::Usage(format!("a frame of {} bytes for a {width}x{height} movie", rgb.len())));
                }
                encoder.write(&rgb)?;
            }
            encoder.finish()
        });
        Ok(Movie { frames: Some(send), encoder: Some(handle) })
    }

    /// Queue the next frame: `pixels` makes its 8-bit RGB rows, top first, on the encoder's thread
    /// (waits while two are queued).
    pub fn push(&mut self, pixels: impl FnOnce() -> Vec<u8> + Send + 'static) -> Result<()> {
        let sent = self.frames.as_ref().map(|f| f.send(Box::new(pixels)).is_ok()).unwrap_or(false);
        if !sent {
            // The encoder stopped: its error says why.
            return Err(self.join().err().unwrap_or_else(|| Error::Usage("the movie's encoder stopped".into())));
        }
        Ok(())
    }

    /// Write what is queued and close the movie.
    pub fn finish(mut self) -> Result<()> {
        self.join()
    }

    fn join(&mut self) -> Result<()> {
        self.frames = None;
        match self.encoder.take() {
            Some(handle) => handle.join().map_err(|_| Error::Usage("the movie's encoder panicked".into()))?,
            None => Ok(()),
        }
    }
}

impl Drop for Movie {
    fn drop(&mut self) {
        let _ = self.join();
    }
}

fn ffmpeg(path: &Path, width: u32, height: u32, fps: f64) -> Result<Encoder> {
    let size = format!("{width}x{height}");
    let spawned = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", &size, "-framerate", &fps.to_string(), "-i", "-"])
        // yuv420p (what players play) needs even sizes: pad an odd one by a pixel.
        .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "18", "-movflags", "+faststart"])
        .arg(path)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn();
    let mut child = match spawned {
        Ok(child) => child,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::Usage(format!(
                "{}: MP4 is encoded by ffmpeg, which is not installed (Debian: apt-get install ffmpeg); or write an animated PNG (-o movie.png) or a PNG sequence (-o frames/%04d.png)",
                path.display()
            )))
        }
        Err(e) => return Err(Error::Usage(format!("{}: cannot start ffmpeg: {e}", path.display()))),
    };
    let input = child.stdin.take().expect("stdin was piped");
    Ok(Encoder::Ffmpeg { child, input, path: path.to_path_buf() })
}

fn apng(path: &Path, width: u32, height: u32, frames: u32, fps: f64) -> Result<Encoder> {
    let file = std::fs::File::create(path).map_err(|e| Error::Usage(format!("{}: cannot write: {e}", path.display())))?;
    let apng = |e: png::EncodingError| Error::Usage(format!("{}: animated PNG: {e}", path.display()));
    let mut encoder = rgb_encoder(std::io::BufWriter::new(file), width, height).map_err(apng)?;
    encoder.set_animated(frames, 0).map_err(apng)?;
    // The delay as a fraction of a second (hundredths: what viewers honour).
    encoder.set_frame_delay((100.0 / fps).round().max(1.0) as u16, 100).map_err(apng)?;
    Ok(Encoder::Apng(encoder.write_header().map_err(apng)?))
}

/// An 8-bit RGB PNG encoder whose file says which tetvr wrote it.
fn rgb_encoder<W: Write>(out: W, width: u32, height: u32) -> std::result::Result<png::Encoder<'static, W>, png::EncodingError> {
    let mut encoder = png::Encoder::new(out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.add_text_chunk(crate::image::SOFTWARE_KEYWORD.to_string(), crate::image::software())?;
    Ok(encoder)
}

impl Encoder {
    fn write(&mut self, rgb: &[u8]) -> Result<()> {
        match self {
            Encoder::Ffmpeg { input, path, .. } => input.write_all(rgb).map_err(|e| Error::Usage(format!("{}: ffmpeg stopped taking frames: {e}", path.display()))),
            Encoder::Apng(writer) => writer.write_image_data(rgb).map_err(|e| Error::Usage(format!("animated PNG: {e}"))),
            Encoder::Sequence { pattern, next, width, height } => {
                let path = sequence_path(pattern, *next);
                let fail = |e: String| Error::Usage(format!("{}: cannot write: {e}", path.display()));
                let file = std::fs::File::create(&path).map_err(|e| fail(e.to_string()))?;
                let mut writer = rgb_encoder(std::io::BufWriter::new(file), *width, *height).and_then(|e| e.write_header()).map_err(|e| fail(e.to_string()))?;
                writer.write_image_data(rgb).and_then(|()| writer.finish()).map_err(|e| fail(e.to_string()))?;
                *next += 1;
                Ok(())
            }
        }
    }

    fn finish(self) -> Result<()> {
        match self {
            Encoder::Ffmpeg { child, input, path } => {
                drop(input);
                let out = child.wait_with_output().map_err(|e| Error::Usage(format!("{}: ffmpeg: {e}", path.display())))?;
                if !out.status.success() {
                    return Err(Error::Usage(format!("{}: ffmpeg failed ({}): {}", path.display(), out.status, String::from_utf8_lossy(&out.stderr).trim())));
                }
                Ok(())
            }
            Encoder::Apng(writer) => writer.finish().map_err(|e| Error::Usage(format!("animated PNG: {e}"))),
            Encoder::Sequence { .. } => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_name_their_format_and_sequences_number_their_frames() {
        assert_eq!(MovieFormat::of(Path::new("a.mp4")).unwrap(), MovieFormat::Mp4);
        assert_eq!(MovieFormat::of(Path::new("a.PNG")).unwrap(), MovieFormat::Apng);
        assert_eq!(MovieFormat::of(Path::new("f/%04d.png")).unwrap(), MovieFormat::PngSequence);
        assert!(MovieFormat::of(Path::new("a.gif")).unwrap_err().to_string().contains(".mp4"));
        assert_eq!(sequence_path(Path::new("f/orbit_%04d.png"), 7), PathBuf::from("f/orbit_0007.png"));
        assert_eq!(sequence_path(Path::new("f/%d.png"), 12), PathBuf::from("f/12.png"));
    }

    #[test]
    fn an_animated_png_holds_every_frame() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.png");
        let mut movie = Movie::create(&path, 3, 2, 4, 10.0).unwrap();
        for k in 0..4u8 {
            movie.push(move || vec![k * 60; 18]).unwrap();
        }
        movie.finish().unwrap();
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        assert_eq!(reader.info().animation_control.map(|a| a.num_frames), Some(4));
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let mut frames = 0;
        while reader.next_frame(&mut buf).is_ok() {
            assert_eq!(buf[0], frames as u8 * 60);
            frames += 1;
        }
        assert_eq!(frames, 4);
    }

    #[test]
    fn a_wrong_frame_size_and_an_absurd_rate_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        assert!(Movie::create(&dir.path().join("m.png"), 3, 2, 1, 0.0).is_err());
        let mut movie = Movie::create(&dir.path().join("m.png"), 3, 2, 1, 10.0).unwrap();
        movie.push(|| vec![0; 5]).unwrap();
        assert!(movie.finish().unwrap_err().to_string().contains("3x2"));
    }
}
