// Drives the `swarmcap view` page in headless Chromium (playwright-core from
// viewer/node_modules, a dev dependency; the browser is Debian's chromium):
// ?frame=N, the arrow keys, Home/End, the step buttons, play and pause, and
// the orbit control (a mouse drag changes the picture). No page errors.
//   node interact.mjs CHROMIUM INDEX_HTML FRAMES
import { pathToFileURL } from 'node:url';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const [chromiumPath, indexHtml, framesArg] = process.argv.slice(2);
const frames = Number(framesArg);
const repo = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const { chromium } = await import(
  pathToFileURL(join(repo, 'viewer', 'node_modules', 'playwright-core', 'index.mjs')).href);

const browser = await chromium.launch({
  executablePath: chromiumPath,
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
         '--disable-quic', '--no-first-run', '--disable-background-networking',
         '--disable-component-update', '--disable-sync'],
});
let failed = 0;
const check = (ok, what) => {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failed++;
};
try {
  const page = await browser.newPage({ viewport: { width: 800, height: 600 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.goto(`${pathToFileURL(indexHtml).href}?frame=2`);
  const frame = async () => Number((await page.textContent('#frame-label')).match(/frame (\d+)/)[1]);
  await page.waitForFunction(() => /frame 2 \//.test(document.querySelector('#frame-label').textContent),
                             null, { timeout: 30000 });
  check(await frame() === 2, '?frame=2 opens frame 2');
  await page.keyboard.press('ArrowRight');
  check(await frame() === 3, 'Right steps to frame 3');
  await page.keyboard.press('Shift+ArrowRight');
  check(await frame() === Math.min(13, frames - 1), 'Shift+Right jumps 10 (clamped to the last frame)');
  await page.keyboard.press('ArrowLeft');
  const afterLeft = await frame();
  check(afterLeft === Math.min(13, frames - 1) - 1, 'Left steps back');
  await page.keyboard.press('Home');
  check(await frame() === 0, 'Home goes to frame 0');
  await page.keyboard.press('End');
  check(await frame() === frames - 1, 'End goes to the last frame');
  await page.click('#prev');
  check(await frame() === frames - 2, 'the previous-frame button');
  await page.click('#first');
  await page.click('#next');
  check(await frame() === 1, 'the first-frame and next-frame buttons');
  await page.click('#last');
  check(await frame() === frames - 1, 'the last-frame button');
  await page.click('#first');
  await page.click('#play');
  check((await page.textContent('#play')) === 'pause', 'play: the button offers pause');
  await page.waitForFunction(() => !/frame 0 \//.test(document.querySelector('#frame-label').textContent),
                             null, { timeout: 30000 });
  check(true, 'playing advances the frame');
  await page.click('#play');
  check((await page.textContent('#play')) === 'play', 'pause: the button offers play');
  const paused = await frame();
  await page.waitForTimeout(600);
  check(await frame() === paused, 'paused: the frame stays');
  // The orbit control: a left drag rotates the view.
  const before = await page.screenshot({ clip: { x: 0, y: 0, width: 800, height: 400 } });
  await page.mouse.move(400, 250);
  await page.mouse.down();
  await page.mouse.move(550, 200, { steps: 8 });
  await page.mouse.up();
  await page.waitForTimeout(200);
  const after = await page.screenshot({ clip: { x: 0, y: 0, width: 800, height: 400 } });
  check(!before.equals(after), 'a mouse drag rotates the view');
  check(errors.length === 0, `no page errors${errors.length ? ': ' + errors.join('; ') : ''}`);
} finally {
  await browser.close();
}
process.exit(failed ? 1 : 0);
