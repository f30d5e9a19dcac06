//! `sumo-gail render`: a top-down animated GIF of a run's FCD output.
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use sumo_gail::render::{self, RenderConfig, RoadShape, Window};

#[derive(Args, Debug)]
#[command(after_help = "The FCD file is what `sumo-gail run --fcd-out` writes (SUMO's own FCD through xml2csv works too; \
its vehicles are drawn 5.0 x 1.8 m, as it has no sizes). Controlled vehicles are blue, SUMO's yellow, a collision red and \
an off-road step magenta, with a ring.")]
pub struct RenderArgs {
    /// The trajectories (`;`-separated FCD CSV).
    pub fcd: PathBuf,
    /// The SUMO network (.net.xml) the run drove on.
    #[arg(long)]
    pub net: PathBuf,
    /// The animated GIF to write.
    #[arg(long)]
    pub out: PathBuf,
    /// First second of simulated time shown (default: the file's first step).
    #[arg(long)]
    pub from: Option<f64>,
    /// Last second shown (default: the file's last step).
    #[arg(long)]
    pub to: Option<f64>,
    /// Frames per second of simulated time (1-50; the FCD has a step every 0.1 s).
    #[arg(long, default_value_t = 10)]
    pub fps: u32,
    /// Image size, pixels (WIDTHxHEIGHT).
    #[arg(long, default_value = "960x540")]
    pub size: String,
    /// Follow this vehicle (the view is centred on it).
    #[arg(long, group = "window")]
    pub follow: Option<String>,
    /// Centre the view on this point: X,Y in network metres.
    #[arg(long, group = "window", allow_negative_numbers = true)]
    pub centre: Option<String>,
    /// Show this rectangle of the network: x0,y0,x1,y1 in network metres (default: the whole network).
    #[arg(long, group = "window", allow_negative_numbers = true)]
    pub region: Option<String>,
    /// With --follow or --centre: the view's width, m.
    #[arg(long, default_value_t = 120.0)]
    pub view_width: f64,
    /// Turn the picture this many degrees counter-clockwise (a diagonal road shown level).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub rotate: f64,
}

impl RenderArgs {
    fn config(&self) -> Result<RenderConfig> {
        let size = match self.size.split_once('x').map(|(w, h)| (w.trim().parse::<u32>(), h.trim().parse::<u32>())) {
            Some((Ok(w), Ok(h))) => (w, h),
            _ => bail!("--size '{}': expected WIDTHxHEIGHT in pixels, e.g. 960x540", self.size),
        };
        let numbers = |flag: &str, text: &str, n: usize, form: &str| -> Result<Vec<f64>> {
            let values: Vec<f64> = text.split(',').map(|v| v.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| anyhow::anyhow!("{flag} '{text}': expected {form}"))?;
            if values.len() != n {
                bail!("{flag} '{text}': expected {form}");
            }
            Ok(values)
        };
        let window = if let Some(id) = &self.follow {
            Window::Follow { id: id.clone(), width: self.view_width }
        } else if let Some(text) = &self.centre {
            let v = numbers("--centre", text, 2, "two numbers X,Y")?;
            Window::Centre { centre: (v[0], v[1]), width: self.view_width }
        } else if let Some(text) = &self.region {
            let v = numbers("--region", text, 4, "four numbers x0,y0,x1,y1")?;
            Window::Region([v[0], v[1], v[2], v[3]])
        } else {
            Window::Network
        };
        let config = RenderConfig { size, fps: self.fps, from: self.from, to: self.to, window, rotation: self.rotate.to_radians() };
        config.validate()?;
        Ok(config)
    }
}

pub fn render(args: RenderArgs) -> Result<()> {
    let started = Instant::now();
    if let Some(refused) = sumo_gail::output::clashes(&[("--out", &args.out)], &[("the FCD file", &args.fcd), ("the network", &args.net)]) {
        anyhow::bail!(refused);
    }
    let config = args.config()?;
    let font = render::load_font()?;
    let road = sumo_gail::env::road_of_network(&args.net).with_context(|| format!("reading the network '{}'", args.net.display()))?;
    let (steps, sizes_known) = render::fcd::read(&args.fcd)?;
    if !sizes_known {
        say_err!("note: '{}' has no vehicle_length / vehicle_width columns: boxes are drawn {} x {} m", args.fcd.display(), render::fcd::DEFAULT_SIZE.0, render::fcd::DEFAULT_SIZE.1);
    }
    let shape = RoadShape::new(&road);
    let done = render::render_gif(&steps, &shape, &config, &font, &args.out)?;
    say!(
        "sumo-gail render: {} frames ({:.1} to {:.1} s at {} fps), {}x{}, {:.1} MB -> {} in {:.1} s",
        done.frames,
        done.from,
        done.to,
        config.fps,
        config.size.0,
        config.size.1,
        done.bytes as f64 / 1e6,
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
