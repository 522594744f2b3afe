//! Recording the viewport: a PNG per recorded step into the run's
//! `frames/` folder, then an MP4 through `ffmpeg` when it is installed.

use std::path::{Path, PathBuf};
use std::process::Command;

use eframe::egui_wgpu::RenderState;

use crate::render::target::Target;

/// A recording in progress.
pub struct Recording {
    /// Folder of the PNG frames.
    pub folder: PathBuf,
    /// Steps between frames.
    pub every: u64,
    /// Frames written.
    pub frames: usize,
}

impl Recording {
    /// Starts recording into `folder` every `every` steps.
    pub fn start(folder: PathBuf, every: u64) -> Result<Self, String> {
        std::fs::create_dir_all(&folder)
            .map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
        Ok(Recording {
            folder,
            every: every.max(1),
            frames: 0,
        })
    }

    /// Writes what `target` shows as the frame of `step`.
    pub fn capture(
        &mut self,
        render_state: &RenderState,
        target: &Target,
        step: u64,
    ) -> Result<(), String> {
        let rgba = target.read_rgba(&render_state.device, &render_state.queue)?;
        let image = image::RgbaImage::from_raw(target.size.0, target.size.1, rgba)
            .ok_or("the viewport's pixels do not fill its size")?;
        let path = self.folder.join(format!("frame_{step:010}.png"));
        image
            .save_with_format(&path, image::ImageFormat::Png)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        self.frames += 1;
        Ok(())
    }

    /// Ends the recording: the frames as `frames.mp4` beside them when
    /// `ffmpeg` is on the PATH; says what was written.
    pub fn finish(self) -> String {
        let pngs = format!("{} frames in {}", self.frames, self.folder.display());
        if self.frames == 0 {
            return pngs;
        }
        match encode_mp4(&self.folder) {
            Ok(mp4) => format!("{pngs}, and {}", mp4.display()),
            Err(why) => format!("{pngs} (no MP4: {why})"),
        }
    }
}

/// Runs ffmpeg over the folder's PNGs.
fn encode_mp4(folder: &Path) -> Result<PathBuf, String> {
    let out = folder.join("frames.mp4");
    let status = Command::new("ffmpeg")
        .args([
            "-y",
            "-loglevel",
            "error",
            "-framerate",
            "30",
            "-pattern_type",
            "glob",
            "-i",
        ])
        .arg(folder.join("frame_*.png"))
        .args([
            "-vf",
            "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            "-c:v",
            "libx264",
            "-pix_fmt",
            "yuv420p",
        ])
        .arg(&out)
        .status()
        .map_err(|e| format!("ffmpeg is not available ({e})"))?;
    if status.success() {
        Ok(out)
    } else {
        Err(format!("ffmpeg failed ({status})"))
    }
}
