-- fluxcamp's language server for `.camp` files in Neovim 0.7 or later: put this file on the
-- runtime path (for example ~/.config/nvim/plugin/fluxcamp.lua) with `fluxcamp` on PATH
-- (`cargo install --path .`). Neovim 0.11 can use fluxcamp-0.11.lua (vim.lsp.config and
-- vim.lsp.enable) instead; this form works from 0.7 on, where neither exists.
local client
vim.api.nvim_create_autocmd({ "BufRead", "BufNewFile" }, {
  pattern = "*.camp",
  callback = function(args)
    vim.bo[args.buf].filetype = "camp"
    vim.bo[args.buf].commentstring = "# %s"
    client = client or vim.lsp.start_client({ name = "fluxcamp", cmd = { "fluxcamp", "lsp" } })
    vim.lsp.buf_attach_client(args.buf, client)
  end,
})
