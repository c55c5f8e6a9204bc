// Render view.html in headless Chromium (Debian's, through playwright-core) and save the
// canvas as a PNG once the page says "rendered".
// usage: node render.mjs URL OUT.png CHROMIUM
import { writeFile } from "node:fs/promises";
import { chromium } from "playwright-core";

const [url, out, executable] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: executable, headless: true,
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"],
});
try {
  const page = await browser.newPage();
  await page.goto(url);
  await page.waitForFunction(() => document.title !== "", null, { timeout: 120000 });
  const title = await page.title();
  if (title !== "rendered") throw new Error(title);
  const data = await page.evaluate(() => document.querySelector("canvas").toDataURL("image/png"));
  await writeFile(out, Buffer.from(data.split(",")[1], "base64"));
} finally {
  await browser.close();
}
