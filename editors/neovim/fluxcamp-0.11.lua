-- fluxcamp's language server for `.camp` files in Neovim 0.11 or later, through the
-- vim.lsp.config / vim.lsp.enable interface 0.11 added: put this file on the runtime path (for
-- example ~/.config/nvim/plugin/fluxcamp.lua) with `fluxcamp` on PATH (`cargo install --path .`).
-- Before 0.11 these calls do not exist ("attempt to call field 'config'"): use fluxcamp.lua.
vim.filetype.add({ extension = { camp = "camp" } })
vim.api.nvim_create_autocmd("FileType", {
  pattern = "camp",
  callback = function(args)
    vim.bo[args.buf].commentstring = "# %s"
  end,
})
vim.lsp.config("fluxcamp", { cmd = { "fluxcamp", "lsp" }, filetypes = { "camp" } })
vim.lsp.enable("fluxcamp")
