// Continuous binaural playback for the "walk it yourself" mode: the clip heard at the current
// pose loops; each new pose's rendering crossfades in at the same place in the clip, so the
// sound goes on and only its direction and room change as you turn and move (Web Audio).

export class LiveSound {
  constructor(fadeS = 0.12) {
    this.fadeS = fadeS;
    this.ctx = null;
    this.current = null; // {src, gain, started, offset, duration}
  }

  /** Crossfades from what plays now to `channels` (Float32Arrays, one per ear) at `rate` Hz. */
  play(channels, rate) {
    this.ctx ??= new AudioContext();
    const ctx = this.ctx;
    if (ctx.state === 'suspended') ctx.resume();
    const buf = ctx.createBuffer(channels.length, channels[0].length, rate);
    channels.forEach((c, i) => buf.copyToChannel(c, i));
    const src = ctx.createBufferSource();
    src.buffer = buf;
    src.loop = true;
    const gain = ctx.createGain();
    src.connect(gain).connect(ctx.destination);
    const now = ctx.currentTime;
    let offset = 0;
    if (this.current) {
      const c = this.current;
      offset = (c.offset + now - c.started) % buf.duration;
      fade(c.gain.gain, now, 0, this.fadeS);
      c.src.stop(now + this.fadeS + 0.02);
    }
    gain.gain.setValueAtTime(0, now);
    gain.gain.linearRampToValueAtTime(1, now + this.fadeS);
    src.start(now, offset);
    this.current = { src, gain, started: now, offset, duration: buf.duration };
  }

  /** Fades out and stops. */
  stop() {
    if (!this.current || !this.ctx) return;
    const now = this.ctx.currentTime;
    fade(this.current.gain.gain, now, 0, this.fadeS);
    this.current.src.stop(now + this.fadeS + 0.02);
    this.current = null;
  }

  get playing() { return Boolean(this.current) && this.ctx?.state === 'running'; }
}

function fade(param, now, to, seconds) {
  param.cancelScheduledValues(now);
  param.setValueAtTime(param.value, now);
  param.linearRampToValueAtTime(to, now + seconds);
}
